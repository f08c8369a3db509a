"""Proof it learns: train the `cartpole` preset until 20 greedy episodes average ≥ 475.

Prints, every `--eval-every` agent steps, the mean ± std return of `--eval-episodes` greedy
(ε = 0) episodes on a separate, separately seeded CartPole-v1, and at the end the env steps and
wall time (training + evaluations) it took to reach the target, or that it did not within
`--max-steps`. Exit code 0 when the target was reached, 1 when not.

    python bench/learn_cartpole.py                    # the cartpole preset as dqn/config.py has it
    python bench/learn_cartpole.py --seed 3 --set learning_rate=5e-4

Target: within 100,000 env steps and 5 minutes on a 2-core CPU. CleanRL's reference
DQN reports 488.69 ± 16.11 after 500,000 steps.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time

# Measured with the values now in the preset (2-core CPU, load average 2-4; seed: env steps to
# the target, wall time): 42: 50,000, 36 s; 1: 92,500, 130 s; 2: 95,000, 100 s; 3: 62,500, 41 s.


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-steps", type=int, default=100_000)
    parser.add_argument("--eval-every", type=int, default=2_500)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--target", type=float, default=475.0)
    parser.add_argument("--seed", type=int, default=None, help="default: the preset's seed")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one value of the preset")
    args = parser.parse_args(argv)

    import torch

    from dqn.config import get_preset
    from dqn.envs import make_env
    from dqn.events import StepEvent
    from dqn.training import evaluate, new_session

    overrides = dict(pair.split("=", 1) for pair in args.set)
    if args.seed is not None:
        overrides["seed"] = str(args.seed)
    overrides.update(total_steps=str(args.max_steps), episodes="0")
    config = get_preset("cartpole").with_overrides(overrides)
    changed = {k: v for k, v in config.to_dict().items()
               if v != get_preset("cartpole").to_dict()[k] and k not in ("total_steps", "episodes")}
    with tempfile.TemporaryDirectory() as run_dir:
        session = new_session(config, run_dir)
        print(f"cartpole preset{' with ' + str(changed) if changed else ''}, seed {config.seed}, "
              f"torch {torch.__version__}, {torch.get_num_threads()} thread(s)", flush=True)
        print(f"machine: {os.cpu_count()} CPU(s) {platform.machine()}, load average "
              f"{os.getloadavg()[0]:.1f} at the start (wall times grow with the load; "
              f"CPU time much less)", flush=True)
        cpu_started = time.process_time()
        eval_env = make_env(config)
        agent = session.agent
        started = time.perf_counter()
        eval_seconds = 0.0
        reached: tuple[int, float, float, float] | None = None
        evals = 0
        for event in agent.train(session.env, session.replay_buffer):
            if not isinstance(event, StepEvent) or event.step % args.eval_every:
                continue
            t0 = time.perf_counter()
            # A new seed per evaluation: 20 fresh starts each time, not the same 20 games.
            result = evaluate(agent, eval_env, args.eval_episodes, 0.0,
                              seed=config.seed + 10_000 + evals)
            evals += 1
            eval_seconds += time.perf_counter() - t0
            wall = time.perf_counter() - started
            cpu = time.process_time() - cpu_started
            print(f"step {event.step:>7,}  ε {event.epsilon:.3f}  greedy return "
                  f"{result.mean:6.1f} ± {result.std:5.1f}  wall {wall:6.1f} s  cpu {cpu:6.1f} s",
                  flush=True)
            if result.mean >= args.target:
                reached = (event.step, wall, result.mean, cpu)
                break
        session.env.close()
        eval_env.close()

    if reached is None:
        wall = time.perf_counter() - started
        print(f"NOT REACHED: mean greedy return < {args.target} within {args.max_steps:,} steps "
              f"({wall:.1f} s wall, {time.process_time() - cpu_started:.1f} s cpu)")
        return 1
    step, wall, mean, cpu = reached
    print(f"REACHED mean greedy return {mean:.1f} ≥ {args.target} over {args.eval_episodes} "
          f"episodes after {step:,} env steps, {wall:.1f} s wall "
          f"({wall - eval_seconds:.1f} s training, {eval_seconds:.1f} s evaluating), "
          f"{cpu:.1f} s of CPU time; load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
