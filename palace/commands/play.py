"""`palace play`: real ALE Pong in the terminal, w = up, s = down."""

from __future__ import annotations

import argparse

from palace.errors import PalaceError

HELP = "play Pong in the terminal (w up, s down, space pause, q leave), beside the agent's view"


def add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speed", type=float, default=1.0,
                        help="game speed, 1 = the Atari's own 60 frames/s (0.25 to 2; default 1)")
    parser.add_argument("--seed", type=int, default=None, help="seed for the game's start")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--agent", metavar="CHECKPOINT", default=None,
                        help="a trained checkpoint whose Q-values are shown (default: an untrained network)")
    add_common(parser)


def check_common(args: argparse.Namespace, checkpoint: str | None) -> None:
    """Refuse absurd values and broken checkpoints before the screen opens."""
    if not 0.25 <= args.speed <= 2.0:  # (NaN is outside too)
        raise PalaceError(f"--speed {args.speed:g} is outside 0.25..2")
    if args.seed is not None and not 0 <= args.seed < 2**32:
        raise PalaceError(f"--seed {args.seed}: must be 0..{2**32 - 1}")
    if checkpoint is not None:
        from dqn.checkpoint import CheckpointError
        from palace.pong import load_pong_agent

        try:
            load_pong_agent(checkpoint)
        except (CheckpointError, OSError) as exc:
            raise PalaceError(" ".join(str(exc).split())) from None


def run(args: argparse.Namespace) -> int:
    check_common(args, args.agent)
    return run_screen(mode="play", checkpoint=args.agent, speed=args.speed, seed=args.seed)


def run_screen(**kwargs: object) -> int:
    from textual.app import App
    from textual.binding import Binding

    from palace.errors import OneLineCrash
    from palace.screens.play import PlayScreen

    class PongApp(OneLineCrash, App):
        TITLE = "DQN Palace · Pong"
        # The palette's key with the same label as in the palace ("^p Commands")
        BINDINGS = [Binding("ctrl+p", "command_palette", "Commands", show=False)]

        def on_mount(self) -> None:
            self.push_screen(PlayScreen(**kwargs), callback=lambda _: self.exit())

    app = PongApp()
    app.run()
    return app.return_code or 0  # 1 when the app stopped on an error
