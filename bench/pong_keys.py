"""How Pong's keys feel: pixels one tap moves, a held key's steadiness, the coast after release.

Real ALE Pong through palace.pong.PongSession, drawn at 32 frames/s, with a simulated terminal:
a tap is one key event; a held key is one event, then, after a 0.5 s auto-repeat delay, 30
repeats a second for 1/3 s. Compares the old hold (0.25 s per press, 0.12 s per repeat) with
the current ActionHold. Our paddle's height is read from the console's RAM (court: 165 px).

    python bench/pong_keys.py
"""

from __future__ import annotations

from palace.pong import DOWN, NOOP, UP, ActionHold, PongSession


class OldHold:
    """The hold before the key-hold rework: a press held 0.25 s, a repeat extended it by 0.12 s."""

    def __init__(self, first_hold: float = 0.25, repeat_hold: float = 0.12) -> None:
        self.first_hold, self.repeat_hold = first_hold, repeat_hold
        self._action, self._until, self._last_press = NOOP, 0.0, -1e9

    def press(self, action: int, now: float) -> None:
        repeating = action == self._action and now - self._last_press < self.first_hold + 0.05
        hold = self.repeat_hold if repeating else self.first_hold
        self._action = action
        self._until = max(self._until, now + hold) if repeating else now + hold
        self._last_press = now

    def current(self, now: float) -> int:
        return self._action if now < self._until else NOOP

    def release(self) -> None:
        self._action, self._until = NOOP, 0.0


def paddle_path(hold, events: list[float], seconds: float) -> list[int]:
    game = PongSession(seed=0, record=False, hold=hold, draw_fps=32)
    try:
        now = 100.0
        for _ in range(40):  # park the paddle at the bottom
            game.hold.press(DOWN, now)
            game.tick(now)
            now += 1 / 32
        game.hold.release()
        for _ in range(40):
            game.tick(now)
            now += 1 / 32
        path, start, pending = [], now, sorted(events)
        while now < start + seconds:
            while pending and pending[0] <= now - start:
                game.hold.press(UP, now)
                pending.pop(0)
            game.tick(now)
            path.append(int(game.env.unwrapped.ale.getRAM()[51]))  # our paddle: RAM byte 51
            now += 1 / 32
        return path
    finally:
        game.close()


def main() -> None:
    for name, make in [("old (0.25 s press, 0.12 s repeat)", OldHold),
                       ("now (2-frame tap, 0.08 s repeat)", ActionHold)]:
        tap = paddle_path(make(), [0.0], 1.0)
        held = paddle_path(make(), [0.0] + [0.5 + k / 30 for k in range(10)], 1.2)
        moves = [a - b for a, b in zip(held, held[1:], strict=False)]
        repeats = moves[18:26]  # 0.56–0.81 s: while the repeats arrive
        print(f"{name}:")
        print(f"  one tap moves {tap[0] - tap[-1]} px of the 165 px court")
        print(f"  held key, during the repeats: {sum(repeats)} px in {len(repeats)} drawn frames, "
              f"per frame {repeats}")
        print(f"  coast after the last repeat: {sum(moves[27:])} px")


if __name__ == "__main__":
    main()
