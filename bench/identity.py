"""Bit-identity check for refactors of dqn/: record seeded runs with one tree, compare with another.

    python bench/identity.py record OUT                       # fresh runs, checkpoints kept in OUT
    python bench/identity.py resume OUT --from OLD            # resume OLD's checkpoints (written by
                                                              # another tree) into OUT
    python bench/identity.py compare OLD NEW                  # same events, weights, random states?

To test a change: export the old tree (`git archive <commit> dqn palace content | tar -x -C
/tmp/old`), run `record` and `resume --from` the old tree's own records with
`PYTHONPATH=/tmp/old` from outside the checkout, then `record` and `resume --from OLD` with the
new tree, and `compare`. Four small real runs: CartPole one-thread and overlapped, the seed
preset (article pipeline, reduced actions, fill, evaluations) and the pong preset (frame buffer,
overlap), each 500-3,000 steps. Every event is kept except `SaveEvent`s (written on a wall-clock
timer) and timings; the final state is hashed tensor by tensor (networks, optimizer, counters,
random states). Slow on a loaded CPU: about 10 minutes per tree.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import torch

from dqn.config import get_preset
from dqn.training import new_session, resume_session

CONFIGS = {
    "cartpole": ("cartpole", {"total_steps": "3000"}),
    "cartpole_overlap": ("cartpole", {"total_steps": "3000", "overlap": "true",
                                      "target_update_interval": "97"}),
    "seed_small": ("seed", {"buffer_size": "2000", "fill_percent": "25", "learning_starts": "100",
                            "batch_size": "8", "total_steps": "500", "episodes": "0",
                            "target_update_unit": "steps", "target_update_interval": "50",
                            "eval_interval": "250", "eval_episodes": "1"}),
    "pong_small": ("pong", {"buffer_size": "3000", "learning_starts": "400", "total_steps": "700",
                            "eval_interval": "0", "batch_size": "8", "target_update_interval": "100"}),
}
RESUMED_TOTAL = {"cartpole": "3600", "cartpole_overlap": "3600", "seed_small": "700",
                 "pong_small": "900"}


def config(name: str) -> Any:
    preset, overrides = CONFIGS[name]
    return get_preset(preset).with_overrides(overrides)


def digest(value: Any) -> Any:
    if isinstance(value, torch.Tensor):
        return hashlib.sha256(value.detach().cpu().contiguous().numpy().tobytes()).hexdigest()[:16]
    if isinstance(value, dict):
        return {str(k): digest(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [digest(v) for v in value]
    return value


def plain(event: Any) -> list[Any]:
    fields = {k: v for k, v in event._asdict().items() if k not in ("seconds", "path")}
    return [type(event).__name__, {k: v if isinstance(v, int | float | list | bool | None) else str(v)
                                   for k, v in fields.items()}]


def record(session: Any, out: Path) -> int:
    events = [plain(e) for e in session.events() if type(e).__name__ != "SaveEvent"]
    agent = session.agent
    # The random actions' stream: the agent's own space (before 2026-12 agents drew from the env's).
    actions = getattr(agent, "action_space", session.env.action_space)
    state = {"agent": digest(agent.state_dict()),
             "rng": hashlib.sha256(repr(agent.rng_state()).encode()).hexdigest()[:16],
             "actions": hashlib.sha256(repr(actions.np_random.bit_generator.state)
                                       .encode()).hexdigest()[:16]}
    session.close()
    out.write_text(json.dumps({"events": events, "state": state}))
    return len(events)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("record", "resume", "compare"))
    parser.add_argument("dirs", nargs="+", type=Path)
    parser.add_argument("--from", dest="source", type=Path, help="resume: the folder whose checkpoints to resume")
    parser.add_argument("--only", default=",".join(CONFIGS), help="comma-separated run names")
    args = parser.parse_args(argv)
    names = args.only.split(",")
    if args.mode == "compare":
        old, new = args.dirs
        same = True
        for path in sorted(old.glob("*.json")):
            a, b = json.loads(path.read_text()), json.loads((new / path.name).read_text())
            events, state = a["events"] == b["events"], a["state"] == b["state"]
            same &= events and state
            print(f"{path.stem}: {len(a['events'])} vs {len(b['events'])} events, identical={events}; "
                  f"final weights, optimizer, counters and random states identical={state}")
        return 0 if same else 1
    out = args.dirs[0]
    out.mkdir(parents=True, exist_ok=True)
    for name in names:
        run = Path(tempfile.mkdtemp(prefix=f"identity-{name}-"))
        if args.mode == "record":
            n = record(new_session(config(name), run), out / f"{name}.json")
            shutil.copytree(run, out / f"{name}-ckpt", dirs_exist_ok=True)
        else:
            if args.source is None:
                parser.error("resume needs --from")
            shutil.copytree(args.source / f"{name}-ckpt", run, dirs_exist_ok=True)
            resumed = resume_session(run, config(name).with_overrides({"total_steps": RESUMED_TOTAL[name]}))
            n = record(resumed, out / f"{name}-resumed.json")
        shutil.rmtree(run, ignore_errors=True)
        print(name, args.mode, n, "events", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
