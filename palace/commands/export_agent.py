"""`palace export-agent`: a trained agent as a small weights-only file, to share or to ship."""

from __future__ import annotations

import argparse
from pathlib import Path

from palace.errors import PalaceError

HELP = "write a checkpoint's acting network alone (half precision by default): a small file that plays"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", metavar="CHECKPOINT",
                        help="a checkpoint written by `palace train` (RUN_DIR/best or /last)")
    parser.add_argument("out", metavar="FILE", help="the weights-only file to write")
    parser.add_argument("--full-precision", action="store_true",
                        help="keep float32 weights (about twice the size)")


def run(args: argparse.Namespace) -> int:
    source, out = Path(args.checkpoint), Path(args.out)
    if not source.is_file():
        raise PalaceError(f"{source}: no such checkpoint file")
    if out.is_dir():
        raise PalaceError(f"{out}: is a folder; give a file name")
    if not out.parent.is_dir():
        raise PalaceError(f"{out}: folder {out.parent} does not exist")
    if out.resolve() == source.resolve():
        raise PalaceError(f"{out}: is the checkpoint itself; write the export elsewhere")
    import torch

    from dqn.checkpoint import CheckpointError, load_agent, load_checkpoint, save_weights

    try:
        payload = load_checkpoint(source)
        agent = load_agent(source)
    except CheckpointError as exc:
        raise PalaceError(str(exc)) from None
    extra = {"exported_from": source.name, **{k: v for k, v in (payload.get("extra") or {}).items()
                                              if k in ("mean_return", "eval_returns", "eval_epsilon")}}
    save_weights(out, agent, agent.config, agent.obs_shape, agent.n_actions,
                 half=not args.full_precision, extra=extra)
    # How far half precision moves the Q-values, on states of the kind the network sees.
    copy = load_agent(out)
    with torch.inference_mode():
        probe = torch.rand((64, *agent.obs_shape), generator=torch.Generator().manual_seed(0))
        before, after = agent.q_online(probe), copy.q_online(probe)
    moved = float((before - after).abs().max())
    same = float((before.argmax(1) == after.argmax(1)).float().mean())
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, "
          f"{'float32' if args.full_precision else 'float16'} weights of step {agent.step}); "
          f"Q-values moved by at most {moved:.2g}, same greedy action on {same:.0%} of 64 "
          "random states")
    return 0
