"""`palace watch`: the trained agent (or yours, or a random policy) plays Pong; ε with +/-,
speed with [ and ]."""

from __future__ import annotations

import argparse

from palace.commands.play import add_common, check_common, run_screen
from palace.errors import PalaceError

HELP = "watch the trained agent (or your checkpoint) play Pong, with its view and Q-values"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", nargs="?", default=None,
                        help="a checkpoint written by `palace train` (default: the trained agent "
                             "that ships with the palace)")
    parser.add_argument("--random", action="store_true",
                        help="watch a random policy instead (the baseline: about -20.7 a game)")
    parser.add_argument("--epsilon", type=float, default=0.05,
                        help="chance of a random action (0 to 1; default 0.05)")
    add_common(parser)


def run(args: argparse.Namespace) -> int:
    if not 0.0 <= args.epsilon <= 1.0:
        raise PalaceError(f"--epsilon {args.epsilon:g} is outside 0..1")
    check_common(args, args.checkpoint, args.random, "--random")
    return run_screen(mode="watch", checkpoint=args.checkpoint, no_agent=args.random,
                      epsilon=args.epsilon, speed=args.speed, seed=args.seed)
