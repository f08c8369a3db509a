"""Room demos: small experiments on the real `dqn` code, one module per room.

A demo is a plain function decorated with `@demo`, whose parameters are typed, defaulted and
bounded, and which returns a list of blocks (`palace.demos.blocks`). The TUI and `palace demo`
render the same blocks. See `palace.demos.base` for the contract.
"""

ROOM_MODULES: dict[str, str] = {
    "drawing-table": "palace.demos.drawing_table",
    "drawing-compass": "palace.demos.drawing_compass",
    "plumb-line": "palace.demos.plumb_line",
    "stone": "palace.demos.stone",
    "stone-shaper": "palace.demos.stone_shaper",
}
