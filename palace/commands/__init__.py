"""One module per `palace` subcommand.

Each module defines `HELP` (one line), `add_arguments(parser)` and `run(args) -> int`.
Modules must be cheap to import: torch, gymnasium and Textual are imported inside `run`.
"""

# (subcommand, module name under palace.commands), in the order `palace --help` lists them.
COMMANDS: list[tuple[str, str]] = [
    ("review", "review"),
    ("stats", "stats"),
    ("play", "play"),
    ("watch", "watch"),
    ("demo", "demo"),
    ("train", "train"),
    ("eval", "eval"),
    ("export-agent", "export_agent"),
    ("check", "check"),
    ("export", "export"),
    ("import", "import_history"),
    ("export-anki", "export_anki"),
    ("workshop", "workshop"),
    ("exercise", "workshop"),  # the same command under the rustlings name
    ("serve", "serve"),
]
