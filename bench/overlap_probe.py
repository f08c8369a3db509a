"""Where the time of an overlapped `nature` training step goes, and what the two cores can give.

    python bench/overlap_probe.py                     # overlapped loop, 3 blocks of 1,000 steps
    python bench/overlap_probe.py --set overlap=false # the one-thread loop, same figures
    python bench/overlap_probe.py --contention        # one update loop alone, then two at once
    python bench/overlap_probe.py --profile 20        # + torch.profiler over 20 updates, by op

Loop mode trains the `nature` preset with bench/train_sps.py's shared hyperparameters (buffer
10,000, batch 32, an update every 4 steps) on PongNoFrameskip-v4, 2,000 steps untimed (learning
starts there), then prints per block of `--block` steps: steps/s, CPU cores used, and per update
the milliseconds of the gradient step (on the learner thread when overlapped), of sampling +
Bellman targets (acting thread), and of the acting thread waiting for the learner. A wait > 0
means the learner is the bottleneck.

Contention mode times batch-32 Nature-CNN gradient steps (forward, backward, fused Adam; one
torch thread) in one process, then in two processes at once: how much one core's update slows
while the other core does the same work. This bounds what any two-thread design can gain here.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def timed(owner: Any, name: str, totals: dict[str, float]) -> None:
    """Wrap `owner.name` so each call adds its wall time to totals[name]."""
    inner = getattr(owner, name)

    def wrapper(*args: Any) -> Any:
        start = time.perf_counter()
        try:
            return inner(*args)
        finally:
            totals[name] += time.perf_counter() - start
            totals[name + "#"] += 1

    setattr(owner, name, wrapper)


def loop(args: argparse.Namespace) -> None:
    import torch
    from train_sps import SHARED

    from dqn.config import get_preset
    from dqn.overlap import OverlappedLearner
    from dqn.training import new_session

    values: dict[str, Any] = {**SHARED, "total_steps": 10_000_000, "episodes": 0,
                              "seed": args.seed, "device": "cpu"}
    values.update(pair.split("=", 1) for pair in args.set)
    config = get_preset("nature").with_overrides(values)
    session = new_session(config, tempfile.mkdtemp(prefix="overlap-probe-"))
    agent, env, buffer = session.agent, session.env, session.replay_buffer
    totals: dict[str, float] = dict.fromkeys(
        ("_gradient_step", "_gradient_step#", "_sample_targets", "_sample_targets#", "wait", "wait#"), 0.0)
    timed(agent, "_gradient_step", totals)
    timed(agent, "_sample_targets", totals)
    if isinstance(agent.learner, OverlappedLearner):
        timed(agent.learner.thread, "wait", totals)  # the acting thread joining the update
    events = agent.train(env, buffer)

    def run(n: int) -> None:
        start = agent.step
        for _ in events:
            if agent.step - start >= n:
                break
        agent.wait_for_learner()

    print(f"torch {torch.__version__}, {os.cpu_count()} cores, overlap={config.overlap}, "
          f"torch_threads={config.torch_threads}, load average {os.getloadavg()[0]:.1f}")
    run(config.learning_starts)
    for _ in range(args.blocks):
        for key in totals:
            totals[key] = 0.0
        start, cpu = time.perf_counter(), time.process_time()
        run(args.block)
        wall = time.perf_counter() - start
        n = max(1.0, totals["_gradient_step#"])
        print(f"{args.block / wall:6.1f} steps/s, {(time.process_time() - cpu) / wall:.2f} cores; "
              f"per update: gradient step {totals['_gradient_step'] / n * 1e3:.1f} ms, sample + "
              f"targets {totals['_sample_targets'] / n * 1e3:.1f} ms, acting thread waits "
              f"{totals['wait'] / n * 1e3:.1f} ms, cycle {wall / n * 1e3:.1f} ms", flush=True)
    if args.profile > 0:
        from torch.profiler import ProfilerActivity, profile

        with profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
            for _ in range(args.profile):  # sample + targets + gradient step, on this thread
                agent._train_q_online(buffer)
        print(prof.key_averages(group_by_input_shape=True).table(
            sort_by="self_cpu_time_total", row_limit=15, max_name_column_width=28,
            max_shapes_column_width=60))


def updates(seconds: float, label: str) -> None:
    """Print the median ms of batch-32 gradient steps, every 20 steps, for `seconds`."""
    import statistics

    import torch

    from dqn.config import get_preset
    from dqn.network import build_network

    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    network = build_network(get_preset("nature"), (4, 84, 84), 6).to(memory_format=torch.channels_last)
    optimizer = torch.optim.Adam(network.parameters(), lr=1e-4, fused=True)
    states = torch.rand(32, 4, 84, 84).contiguous(memory_format=torch.channels_last)

    def step() -> None:
        loss = network(states).max(dim=1).values.square().mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    for _ in range(5):
        step()
    times = []
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        start = time.perf_counter()
        step()
        times.append(time.perf_counter() - start)
    print(f"{label}: {statistics.median(times) * 1e3:.1f} ms per update (median of {len(times)})",
          flush=True)


def contention(seconds: float) -> None:
    command = [sys.executable, __file__, "--updates-for", str(seconds)]
    subprocess.run([*command, "--label", "alone"], check=True)
    both = [subprocess.Popen([*command, "--label", f"two at once, process {k}"]) for k in (1, 2)]
    for process in both:
        process.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=3)
    parser.add_argument("--block", type=int, default=1_000, help="steps per printed block")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one of the nature preset's values (repeatable)")
    parser.add_argument("--profile", type=int, default=0, metavar="N",
                        help="then profile N updates (one thread, in isolation) by op")
    parser.add_argument("--contention", action="store_true",
                        help="time update loops alone and two at once instead")
    parser.add_argument("--seconds", type=float, default=8.0, help="contention: seconds per loop")
    parser.add_argument("--switch-interval", type=float, default=0.0,
                        help="set sys.setswitchinterval first, in seconds (training keeps at most 0.0005)")
    parser.add_argument("--updates-for", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--label", default="", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.blocks < 1 or args.block < 1 or args.seconds <= 0:
        parser.error("--blocks, --block and --seconds must be positive")
    if args.switch_interval > 0:
        sys.setswitchinterval(args.switch_interval)
    if args.updates_for is not None:
        updates(args.updates_for, args.label)
    elif args.contention:
        contention(args.seconds)
    else:
        loop(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
