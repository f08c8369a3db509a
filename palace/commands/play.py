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
                        help="a checkpoint whose Q-values are shown (default: the trained agent "
                             "that ships with the palace)")
    parser.add_argument("--untrained", action="store_true",
                        help="show an untrained network's Q-values instead")
    add_common(parser)


def check_common(args: argparse.Namespace, checkpoint: str | None, no_agent: bool,
                 no_agent_flag: str) -> None:
    """Refuse absurd values and broken checkpoints before the screen opens.

    `checkpoint` None with `no_agent` False means the shipped agent, which must be there."""
    if not 0.25 <= args.speed <= 2.0:  # (NaN is outside too)
        raise PalaceError(f"--speed {args.speed:g} is outside 0.25..2")
    if args.seed is not None and not 0 <= args.seed < 2**32:
        raise PalaceError(f"--seed {args.seed}: must be 0..{2**32 - 1}")
    if no_agent:
        if checkpoint is not None:
            raise PalaceError(f"{no_agent_flag} plays without an agent; drop {checkpoint} or {no_agent_flag}")
        return
    from dqn.checkpoint import CheckpointError
    from palace.pong import load_pong_agent, shipped_agent

    try:
        path = checkpoint or shipped_agent()
    except PalaceError as exc:
        raise PalaceError(f"{exc}, or use {no_agent_flag}") from None
    try:
        load_pong_agent(path)
    except (CheckpointError, OSError) as exc:
        raise PalaceError(" ".join(str(exc).split())) from None


def run(args: argparse.Namespace) -> int:
    check_common(args, args.agent, args.untrained, "--untrained")
    return run_screen(mode="play", checkpoint=args.agent, no_agent=args.untrained,
                      speed=args.speed, seed=args.seed)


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
