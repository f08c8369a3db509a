"""Training steps per second: the project's `nature` trainer against Stable-Baselines3's DQN.

    python bench/train_sps.py                      # 20,000 steps each, chunks of 2,000
    python bench/train_sps.py --with-serial        # + our one-thread loop, in the same run
    python bench/train_sps.py --sb3-threads 0 --set overlap=false   # one SB3, our serial loop
    python bench/train_sps.py --only ours --preset seed --steps 3000
    python bench/train_sps.py --steps 2000 --chunk 2000 --updates 200   # + one update, in isolation

Both learners train on PongNoFrameskip-v4 on the CPU with the same hyperparameters: replay
buffer 10,000, batch 32, learning starts after 2,000 steps, one update every 4 steps, target
synced every 1,000 steps, Adam 1e-4, γ 0.99, Huber loss, gradient norm clipped at 10, and ε
falling linearly from 1.0 to 0.01 over 100,000 steps (so 1.0 → 0.80 over a 20k-step run).
Preprocessing: ours is the nature pipeline (AtariPreprocessing: 30 no-ops, frame skip 4 with a
max over the last two frames, 84×84 grey; FrameStackObservation(4)); SB3's is `make_atari_env`
(AtariWrapper with the same no-ops, skip, max and size, no life-loss terminal, no reward clip)
+ VecFrameStack(4). SB3 also presses FIRE at reset (its FireResetEnv), a few frames per game.

Fairness on a busy machine: the two run in the same process, alternately, in chunks of
`--chunk` steps (ours 2,000 steps, SB3 2,000 steps, ours the next 2,000, ...), each learner
continuing where its last chunk stopped. Only wall time inside the chunks is counted. The ratio
is printed from the totals and as the median of the per-chunk ratios (robust to a load spike in
one chunk).

Threads: SB3 runs twice by default, as two learners in the same alternation: on one torch
intra-op thread (`sb3-1t`) and on torch's default, one per core (`sb3-2t` here); each setting
is applied before each of its chunks (`--sb3-threads` picks others). Ours runs the nature
preset's own setting: one intra-op thread, and (overlap) its gradient step on a second Python
thread while the next 4 steps are played, so it too uses both cores. `--threads N` sets our
intra-op threads instead; `--with-serial` adds our one-thread loop (`ours-serial`). The ratio
of every ours/SB3 pair is printed.

Denormal floats: ours flushes them to zero on the CPU (`flush_denormal`, on in every preset):
without it, as Adam's running averages shrink, denormals fill the updates and the step time
grew 1.5x within 5,000 learning steps (measured, both learners). SB3 runs with torch's default
(kept); `--sb3-flush-denormal` gives it the flag too, to separate the flag from the code.

Ours is timed as `AgentDQN.train` (acting, storing, learning, target sync, ε, events): the same
loop `palace train` runs, without the checkpoint writes (SB3's `learn` writes none either).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable, Iterator
from typing import Any

# The shared hyperparameters, in our config's names; SB3's arguments are derived from these.
SHARED = {
    "buffer_size": 10_000, "batch_size": 32, "learning_starts": 2_000, "train_frequency": 4,
    "target_update_interval": 1_000, "learning_rate": 1e-4, "gamma": 0.99,
    "max_grad_norm": 10.0, "epsilon_start": 1.0, "epsilon_min": 0.01,
    "epsilon_decay_steps": 100_000,
}
ENV_ID = "PongNoFrameskip-v4"


def ours_stepper(preset: str, steps: int, seed: int,
                 overrides: dict[str, str]) -> tuple[Callable[[int], None], str]:
    """A function that trains our agent `n` more steps (one generator, never restarted)."""
    import tempfile

    import torch

    from dqn.config import get_preset
    from dqn.training import new_session

    values: dict[str, Any] = {"total_steps": steps, "episodes": 0, "seed": seed, "device": "cpu"}
    if preset == "nature":
        values.update(SHARED)
    values.update(overrides)
    config = get_preset(preset).with_overrides(values)
    session = new_session(config, tempfile.mkdtemp(prefix="train-sps-"))
    agent, env, buffer = session.agent, session.env, session.replay_buffer
    # A preset that fills its buffer with random play first (seed: 20 %) does that untimed,
    # before the first chunk: the figure is for training steps.
    if config.fill_percent > 0:
        agent.fill(env, buffer, config.fill_percent)
    events: Iterator[Any] = agent.train(env, buffer, steps=steps)

    def run(n: int) -> None:
        before = agent.step
        for _ in events:
            if agent.step - before >= n:
                break
        agent.wait_for_learner()  # an update still in flight belongs to this chunk's time

    run.update = lambda: agent._train_q_online(buffer)  # type: ignore[attr-defined]
    run.threads = config.torch_threads or torch.get_num_threads()  # type: ignore[attr-defined]
    run.flush_denormal = config.flush_denormal  # type: ignore[attr-defined]
    run.note = ", gradient step on a second thread (overlap)" if config.overlap else ""  # type: ignore[attr-defined]
    label = (f"ours ({preset} preset, replay={config.replay}, buffer {config.buffer_size:,}, "
             f"batch {config.batch_size}, train every {config.train_frequency})")
    return run, label


def sb3_stepper(steps: int, seed: int) -> tuple[Callable[[int], None], str]:
    """A function that trains SB3's DQN `n` more steps, keeping its env and counters."""
    import ale_py
    import gymnasium as gym
    from stable_baselines3 import DQN
    from stable_baselines3.common.env_util import make_atari_env
    from stable_baselines3.common.vec_env import VecFrameStack

    from dqn.schedules import linear_epsilon

    gym.register_envs(ale_py)
    venv = make_atari_env(ENV_ID, n_envs=1, seed=seed,
                          wrapper_kwargs={"terminal_on_life_loss": False, "clip_reward": False})
    venv = VecFrameStack(venv, n_stack=4)
    s = SHARED
    model = DQN("CnnPolicy", venv, buffer_size=s["buffer_size"], batch_size=s["batch_size"],
                learning_starts=s["learning_starts"], train_freq=s["train_frequency"],
                gradient_steps=1, target_update_interval=s["target_update_interval"],
                learning_rate=s["learning_rate"], gamma=s["gamma"],
                max_grad_norm=s["max_grad_norm"], exploration_initial_eps=s["epsilon_start"],
                exploration_final_eps=s["epsilon_min"], optimize_memory_usage=False,
                device="cpu", seed=seed, verbose=0)
    # SB3 spreads ε over a fraction of each learn() call's budget; learning in chunks would
    # restart that line every chunk. Pin it to the same per-step line as ours instead.
    model.exploration_schedule = lambda _progress: linear_epsilon(
        model.num_timesteps, s["epsilon_start"], s["epsilon_min"], s["epsilon_decay_steps"])

    def run(n: int) -> None:
        model.learn(total_timesteps=n, reset_num_timesteps=False)

    def update() -> None:
        model.policy.set_training_mode(True)
        model.train(gradient_steps=1, batch_size=s["batch_size"])

    run.update = update  # type: ignore[attr-defined]
    return run, "SB3 DQN(CnnPolicy) " + _version("stable_baselines3")


def time_updates(learners: dict[str, tuple[Callable[[int], None], str]], threads: dict[str, int],
                 updates: int, flush: dict[str, bool]) -> None:
    """Median wall and mean CPU milliseconds of one gradient update, in alternating blocks of 10."""
    import torch

    wall: dict[str, list[float]] = {name: [] for name in learners}
    cpu: dict[str, float] = dict.fromkeys(learners, 0.0)
    for _ in range(max(1, updates // 10)):
        for name, (run, _) in learners.items():
            torch.set_num_threads(threads[name])
            torch.set_flush_denormal(flush[name])
            update = run.update  # type: ignore[attr-defined]
            cpu_start = time.process_time()
            for _ in range(10):
                start = time.perf_counter()
                update()
                wall[name].append(time.perf_counter() - start)
            cpu[name] += time.process_time() - cpu_start
    for name in learners:
        print(f"{name}: one update (batch sample + gradient step) {statistics.median(wall[name]) * 1e3:.1f} ms "
              f"median wall, {cpu[name] / len(wall[name]) * 1e3:.1f} ms CPU")


def _version(module: str) -> str:
    return __import__(module).__version__


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="agent steps per learner")
    parser.add_argument("--chunk", type=int, default=2_000, help="steps per alternation")
    parser.add_argument("--threads", type=int, default=0,
                        help="our torch intra-op threads (0 = the preset's torch_threads)")
    parser.add_argument("--sb3-threads", default="1,0",
                        help="SB3's torch intra-op threads, one SB3 learner per comma-separated "
                        "value (0 = torch's default, one per core)")
    parser.add_argument("--sb3-flush-denormal", action="store_true",
                        help="give SB3 our CPU flag too: denormal floats flushed to zero")
    parser.add_argument("--with-serial", action="store_true",
                        help="also time our one-thread loop (overlap=false) in the same run")
    parser.add_argument("--interop-threads", type=int, default=1,
                        help="torch.set_num_interop_threads for both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--preset", default="nature", help="our preset (seed: no SB3 twin)")
    parser.add_argument("--only", choices=("ours", "sb3"), help="time one learner only")
    parser.add_argument("--updates", type=int, default=0,
                        help="then time this many single gradient updates of each, in isolation "
                        "(sample + Bellman update + optimizer step; no env, no acting)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one of our config values (repeatable)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.chunk < 1:
        parser.error("--steps and --chunk must be >= 1")
    if args.preset != "nature" and args.only != "ours":
        parser.error("only the nature preset has an SB3 twin: add --only ours")

    import torch

    default_threads = torch.get_num_threads()  # torch's own choice, before anyone sets it
    torch.set_num_interop_threads(args.interop_threads)
    overrides = dict(pair.split("=", 1) for pair in args.set)
    if args.threads > 0:
        overrides["torch_threads"] = str(args.threads)

    learners: dict[str, tuple[Callable[[int], None], str]] = {}
    threads: dict[str, int] = {}
    flush: dict[str, bool] = {}  # torch.set_flush_denormal before each chunk (a per-thread flag)
    if args.only in (None, "ours"):
        variants = {"ours": overrides}
        if args.with_serial:
            variants["ours-serial"] = {**overrides, "overlap": "false"}
        for name, values in variants.items():
            learners[name] = ours_stepper(args.preset, args.steps, args.seed, values)
            threads[name] = learners[name][0].threads  # type: ignore[attr-defined]
            flush[name] = learners[name][0].flush_denormal  # type: ignore[attr-defined]
    if args.only in (None, "sb3"):
        for value in args.sb3_threads.split(","):
            n = int(value) or default_threads
            name = f"sb3-{n}t"
            learners[name] = sb3_stepper(args.steps, args.seed)
            threads[name] = n
            flush[name] = args.sb3_flush_denormal
    print(f"torch {torch.__version__}, CPU, {os.cpu_count()} cores, torch default intra-op "
          f"threads {default_threads}, interop threads {torch.get_num_interop_threads()}, "
          f"load average {os.getloadavg()[0]:.1f} at start")
    for name, (run, label) in learners.items():
        extra = getattr(run, "note", "")
        print(f"  {name}: {label}; intra-op threads {threads[name]}{extra}; denormals "
              f"{'flushed to zero' if flush[name] else 'kept (torch default)'}")
    print(f"{args.steps:,} steps each on {ENV_ID}, alternating in chunks of {args.chunk:,}")

    # Wall time is what a learner waits; CPU time (this process, all its threads) is what the
    # learner itself consumed, which other programs on a busy machine disturb less.
    seconds: dict[str, list[float]] = {name: [] for name in learners}
    cpu_seconds: dict[str, list[float]] = {name: [] for name in learners}
    done = 0
    while done < args.steps:
        n = min(args.chunk, args.steps - done)
        line = [f"steps {done + 1:>6,}-{done + n:<6,}"]
        for name, (run, _) in learners.items():
            torch.set_num_threads(threads[name])
            torch.set_flush_denormal(flush[name])
            start, cpu_start = time.perf_counter(), time.process_time()
            run(n)
            elapsed = time.perf_counter() - start
            seconds[name].append(elapsed)
            cpu_seconds[name].append(time.process_time() - cpu_start)
            line.append(f"{name} {n / elapsed:6.1f} steps/s")
        print("  ".join(line), flush=True)
        done += n

    totals = {name: args.steps / sum(times) for name, times in seconds.items()}
    for name, sps in totals.items():
        cpu = sum(cpu_seconds[name])
        print(f"{name}: {sps:.1f} steps/s ({sum(seconds[name]):.1f} s for {args.steps:,} steps; "
              f"{args.steps / cpu:.1f} steps per CPU second)")
    for ours in (name for name in totals if name.startswith("ours")):
        for other in (name for name in totals if name.startswith("sb3")):
            per_chunk = [s / o for o, s in zip(seconds[ours], seconds[other], strict=True)]
            cpu_ratio = sum(cpu_seconds[other]) / sum(cpu_seconds[ours])
            print(f"ratio {ours}/{other}: {totals[ours] / totals[other]:.2f}x "
                  f"(median of per-chunk ratios {statistics.median(per_chunk):.2f}x; "
                  f"per CPU second {cpu_ratio:.2f}x)")
    if args.updates > 0:
        time_updates(learners, threads, args.updates, flush)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
