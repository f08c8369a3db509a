"""`palace train`: train a real DQN agent, with a progress bar, metrics, plots and checkpoints.

Every argument is checked before torch is imported, so a typo costs nothing. The run folder gets:
    config.json   every hyperparameter of the run (the preset + --seed + --set + budget)
    metrics.csv   one row per finished episode (palace.runlog.FIELDS)
    eval.csv      one row per evaluation during training (eval_interval > 0)
    metrics.png   reward, loss and ε per episode, smoothed, and the evaluations
    last          the newest checkpoint (about every 30 s, less often with a big replay
                  buffer; at the end, on Ctrl-C and on SIGTERM)
    best          the checkpoint with the best evaluation mean (or, without evaluations,
                  the best mean return over the last 10 episodes)
    replay-<step>.pt  the replay buffer `last` names (up to replay_save_mb, see dqn.training)
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from palace.commands.values import device_name, key_values, whole_number
from palace.errors import PalaceError

if TYPE_CHECKING:
    from dqn.config import Config

HELP = "train a DQN agent (progress bar, metrics.csv, metrics.png, checkpoints last and best)"


EPILOG = """\
The run folder gets config.json, metrics.csv (one row per episode), eval.csv (one row per
evaluation: every eval_interval steps, eval_episodes games at eval_epsilon), metrics.png
(reward, loss, ε and the evaluations), and the checkpoints `last` (about every 30 s, at the
end, on Ctrl-C and on SIGTERM) and `best` (best evaluation mean; without evaluations, best
mean return of the last 10 episodes from checkpoint_min_episodes on). Ctrl-C stops at the
next step, saves `last` and exits with code 130; an episode cut short is not counted. The
replay buffer is saved next to `last` when it takes at most replay_save_mb MiB (4096 by
default), so --resume continues the same run; otherwise the resumed run refills it first.

examples:
  palace train --preset cartpole
  palace train --preset pong --run-dir ~/runs/pong      (the shipped agent's run; hours)
  palace train --preset seed --episodes 50 --set batch_size=32 --run-dir runs/pong
  palace train --resume runs/pong --episodes 100
  palace eval runs/pong/best --episodes 5 --gif pong.gif
"""


def _hyperparameters() -> str:
    """Every config field with its help text, for `palace train --help`."""
    import textwrap

    from dqn.config import Config

    lines = ["hyperparameters (--set KEY=VALUE; each preset's values are in dqn/config.py):"]
    for key, text in Config.help_lines():
        lines.append(textwrap.fill(text, width=96, initial_indent=f"  {key:<24}",
                                   subsequent_indent=" " * 26))
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EPILOG + "\n" + _hyperparameters()
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    # Values are taken as text and checked in `validate`, so that every refusal is one line
    # ("palace: error: ...") rather than argparse's usage dump.
    parser.add_argument("--preset", metavar="NAME",
                        help="hyperparameter preset: seed (the article's Pong), nature (the "
                        "paper's Pong pipeline), pong (nature as the shipped agent was "
                        "trained) or cartpole (learns in minutes)")
    parser.add_argument("--steps", metavar="N",
                        help="train until the run has taken N agent steps in total")
    parser.add_argument("--episodes", metavar="N",
                        help="train until the run has finished N episodes in total "
                        "(default: the preset's own budget)")
    parser.add_argument("--run-dir", metavar="DIR",
                        help="folder for config.json, metrics.csv, metrics.png and checkpoints "
                        "(default: runs/<preset>-<timestamp> under the current directory)")
    parser.add_argument("--seed", metavar="S", help="random seed (default: the preset's)")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                        dest="overrides",
                        help="override one hyperparameter, e.g. --set gamma=0.95 (repeatable)")
    parser.add_argument("--resume", metavar="DIR",
                        help="continue the run in DIR from its `last` checkpoint: same config, "
                        "step, episode, ε and optimizer state; --steps/--episodes then set a "
                        "new total")
    parser.add_argument("--device", metavar="DEV",
                        help="torch device: auto, cpu, cuda, cuda:N or mps (default: the config's)")


@dataclass(frozen=True)
class TrainPlan:
    """Everything `run` needs, all of it checked: nothing here needs torch."""

    config: Config
    run_dir: Path
    resume: bool


def _positive_int(flag: str, text: str) -> int:
    return whole_number(flag, text, minimum=1)


def _parse_overrides(pairs: list[str]) -> dict[str, str]:
    return key_values(pairs, lambda pair: f"--set {pair!r}: expected KEY=VALUE, e.g. --set gamma=0.95")


def _check_writable(run_dir: Path) -> None:
    """Create the folder and prove a file can be written there, before any training."""
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        probe = run_dir / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise PalaceError(f"--run-dir {run_dir}: cannot write there ({exc.strerror or exc})") from None


SEED_LIMIT = 2**32  # numpy's legacy seeding, hence every seeded part, takes 0..2^32-1


def _check_runnable(config: Config, where: str) -> None:
    """What the config's values allow but this machine or library cannot do, in one line:
    a seed numpy refuses, an env id Gymnasium does not know, a replay buffer larger than memory."""
    if not 0 <= config.seed < SEED_LIMIT:
        raise PalaceError(f"{where}seed {config.seed}: must be 0..{SEED_LIMIT - 1} "
                          "(numpy seeds take 32 bits)")
    import gymnasium as gym

    from dqn.envs import register_ale

    register_ale()
    if config.env_id not in gym.registry:
        import difflib

        near = difflib.get_close_matches(config.env_id, list(gym.registry), n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise PalaceError(f"{where}env_id {config.env_id!r}: no such Gymnasium environment{hint}")
    need = _replay_bytes(config, gym)
    total = _physical_memory()
    if need is not None and total is not None and need > total:
        raise PalaceError(f"{where}buffer_size {config.buffer_size:,}: the replay buffer needs "
                          f"{need / 2**30:,.1f} GiB, more than this machine's "
                          f"{total / 2**30:,.1f} GiB; lower --set buffer_size")


def _replay_bytes(config: Config, gym: Any) -> int | None:
    """Bytes the replay buffer will allocate (states twice, or one frame per slot)."""
    if config.pipeline == "vector":
        try:
            env = gym.make(config.env_id)
            shape = env.observation_space.shape or (1,)
            env.close()
        except Exception:  # noqa: BLE001 — the env's own error comes when training builds it
            return None
        import math

        per_state = 4 * math.prod(int(d) for d in shape)  # float32
        return config.buffer_size * (2 * per_state + 6)
    frame = config.resize * config.resize
    if config.replay == "frames":
        return config.buffer_size * (frame + 8)
    return config.buffer_size * (2 * config.concatenate * frame + 6)


def _check_logs(run_dir: Path) -> None:
    """metrics.csv and eval.csv, which a resume rewrites up to its checkpoint, are readable."""
    from palace.runlog import EVAL_FIELDS, FIELDS, _read_rows

    for name, fields, key in (("metrics.csv", FIELDS, "episode"), ("eval.csv", EVAL_FIELDS, "step")):
        path = run_dir / name
        if not os.path.lexists(path):
            continue
        if path.is_symlink() or not path.is_file():
            raise PalaceError(f"{path}: is not a regular file (the run's {name})")
        try:
            for row in _read_rows(path, fields):
                int(row[key])
        except (ValueError, TypeError, KeyError, csv.Error, UnicodeDecodeError) as exc:
            raise PalaceError(f"{path}: unreadable ({' '.join(str(exc).split())[:100]}); "
                              "move it aside to resume without it") from None
        except OSError as exc:
            raise PalaceError(f"{path}: cannot read ({exc.strerror or exc})") from None


def _physical_memory() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _default_run_dir(preset: str) -> Path:
    base = Path("runs") / f"{preset}-{time.strftime('%Y%m%d-%H%M%S')}"
    candidate, n = base, 1
    while candidate.exists():  # two runs started in the same second
        n += 1
        candidate = base.with_name(f"{base.name}-{n}")
    return candidate


def validate(args: argparse.Namespace) -> TrainPlan:
    """Check the arguments and build the run's config; refuse with a PalaceError (one line)."""
    from dqn.config import Config, ConfigError, check_combination, get_preset

    if args.steps is not None and args.episodes is not None:
        raise PalaceError("give --steps or --episodes, not both")
    budget: dict[str, Any] = {}
    if args.steps is not None:
        budget = {"total_steps": _positive_int("--steps", args.steps), "episodes": 0}
    if args.episodes is not None:
        budget = {"episodes": _positive_int("--episodes", args.episodes), "total_steps": 0}
    device = {"device": device_name("--device", args.device)} if args.device is not None else {}

    if args.resume is not None:
        for flag, value in (("--preset", args.preset), ("--seed", args.seed),
                            ("--set", args.overrides), ("--run-dir", args.run_dir)):
            if value:
                raise PalaceError(f"{flag} cannot be combined with --resume: a resumed run keeps "
                                  "its own config and folder")
        run_dir = Path(args.resume)
        if not run_dir.is_dir():
            raise PalaceError(f"--resume {run_dir}: no such run folder")
        if not (run_dir / "last").is_file():
            raise PalaceError(f"--resume {run_dir}: no `last` checkpoint in it")
        config_path = run_dir / "config.json"
        try:
            import json

            config = Config.from_dict(json.loads(config_path.read_text(encoding="utf-8")))
            config = config.with_overrides({**budget, **device})
        except FileNotFoundError:
            raise PalaceError(f"--resume {run_dir}: no config.json in it") from None
        except IsADirectoryError:
            raise PalaceError(f"{config_path}: is a folder, not the run's config") from None
        except (ValueError, ConfigError, TypeError, AttributeError, RecursionError) as exc:
            # JSONDecodeError and UnicodeDecodeError are ValueErrors; a list or a number
            # where an object belongs is a TypeError or AttributeError in from_dict.
            raise PalaceError(f"{config_path}: not a run config "
                              f"({' '.join(str(exc).split())[:100]})") from None
        except OSError as exc:
            raise PalaceError(f"{config_path}: cannot read ({exc.strerror or exc})") from None
        _check_logs(run_dir)
        _check_runnable(config, f"{config_path}: ")
        from palace.paths import clean_stale_temps

        # Saves cut short (a kill, a power cut) leave temp files beside last/best and the
        # replay file; an hour-old one belongs to no save under way.
        clean_stale_temps(run_dir, (".last.*.tmp", ".best.*.tmp", ".replay-*.tmp*",
                                    ".metrics.*.tmp", ".eval.*.tmp", ".*.json.*.tmp"))
        _check_writable(run_dir)
        return TrainPlan(config=config, run_dir=run_dir, resume=True)

    if not args.preset:
        raise PalaceError("--preset is required (seed, nature, pong or cartpole), or --resume DIR")
    try:
        config = get_preset(args.preset)
        overrides = _parse_overrides(args.overrides)
        if args.seed is not None:
            overrides["seed"] = args.seed
        config = config.with_overrides({**overrides, **budget, **device})
        check_combination(config)
    except ConfigError as exc:
        raise PalaceError(f"{exc}") from None
    _check_runnable(config, "")
    run_dir = Path(args.run_dir) if args.run_dir else _default_run_dir(config.preset)
    if (run_dir / "last").exists():
        raise PalaceError(f"--run-dir {run_dir}: already holds a run; continue it with "
                          f"--resume {run_dir} or pick another folder")
    left = [name for name in ("best", "metrics.csv", "eval.csv") if os.path.lexists(run_dir / name)]
    if left:  # a run killed before its first `last`: a new one would keep its old `best`
        raise PalaceError(f"--run-dir {run_dir}: holds {', '.join(left)} of an earlier run with "
                          "no `last` to resume; pick another folder or move them aside")
    _check_writable(run_dir)
    return TrainPlan(config=config, run_dir=run_dir, resume=False)


class _StopRequest:
    """Ctrl-C asks the loop to stop at the next step (so `last` is saved whole); a second
    Ctrl-C raises KeyboardInterrupt at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None

    def __enter__(self) -> _StopRequest:
        self._previous = signal.signal(signal.SIGINT, self._handle)
        # SIGTERM (a logout, `kill`, a session ending) stops the same way: `last` saved.
        self._previous_term = signal.signal(signal.SIGTERM, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc: object) -> None:
        signal.signal(signal.SIGINT, self._previous)
        signal.signal(signal.SIGTERM, self._previous_term)

    def __call__(self) -> bool:
        return self.requested


def _fmt(value: float | None, spec: str = ".4f") -> str:
    return "–" if value is None else format(value, spec)


def run(args: argparse.Namespace) -> int:
    plan = validate(args)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from dqn.checkpoint import CheckpointError
    from dqn.config import ConfigError
    from dqn.events import EpisodeEvent, StepEvent
    from dqn.training import EvalEvent, FillEvent, SaveEvent, new_session, resume_session
    from palace.runlog import EvalLog, MetricsLog, plot_metrics

    config, run_dir = plan.config, plan.run_dir
    console = Console(stderr=True)
    try:
        if plan.resume:
            session = resume_session(run_dir, config)
        else:
            session = new_session(config, run_dir)
    except (CheckpointError, ConfigError) as exc:
        if not plan.resume and not any(run_dir.iterdir()):
            run_dir.rmdir()  # made by the write check a moment ago; leave nothing behind
        raise PalaceError(str(exc)) from None
    agent = session.agent
    from palace.paths import write_file

    text = (json.dumps(config.to_dict(), indent=2) + "\n").encode("utf-8")
    write_file(run_dir / "config.json", lambda fh: fh.write(text), "the run's config.json")
    by_steps = config.total_steps > 0
    total = config.total_steps if by_steps else config.episodes
    unit = "steps" if by_steps else "episodes"
    done_so_far = agent.step if by_steps else session.finished_episodes
    if plan.resume and done_so_far >= total:
        session.close()
        print(f"{run_dir} is already at {done_so_far} {unit} (budget {total}); nothing to do. "
              f"Give a larger --{unit} to train on.", flush=True)
        return 0
    verb = "resuming" if plan.resume else "training"
    print(f"{verb} {config.preset} in {run_dir} on {agent.device}: {done_so_far}/{total} {unit}"
          f" done, ε {agent.epsilon:.3f}", flush=True)

    metrics_path, png_path = run_dir / "metrics.csv", run_dir / "metrics.png"
    progress = Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TextColumn("ε {task.fields[eps]} · reward {task.fields[reward]} · loss "
                   "{task.fields[loss]} · frames {task.fields[frames]} · {task.fields[sps]} steps/s"),
        TimeElapsedColumn(), console=console, transient=False,
        disable=not console.is_terminal,  # without a terminal: the log lines below instead
    )
    fields = {"eps": f"{agent.epsilon:.3f}", "reward": "–", "loss": "–", "frames": agent.frames,
              "sps": "–"}
    started = time.monotonic()
    speed_mark = (started, agent.step)
    best_saves = 0
    eval_log = EvalLog(run_dir / "eval.csv", keep_steps=agent.step if plan.resume else 0) \
        if config.eval_interval > 0 else None
    last_saved: list[int | None] = [session.agent.step if plan.resume else None]
    try:
        with _StopRequest() as stop, MetricsLog(metrics_path, keep_episodes=session.finished_episodes
                                                if plan.resume else 0) as log, progress:
            # One clock for both logs: the run's training time, kept in `last` (an older
            # checkpoint without it: the time of the last episode row kept).
            if session.wall_offset is None:
                session.wall_offset = log.wall_offset
            log.wall_offset = 0.0
            if eval_log is not None:
                eval_log.wall_offset = 0.0
            task = progress.add_task(unit, total=total, completed=done_so_far, **fields)
            fill_task = None
            for event in session.events(stop):
                if isinstance(event, StepEvent):
                    if event.loss is not None:
                        fields["loss"] = _fmt(event.loss)
                    if event.step % 25 == 0:  # the bar redraws ~10×/s anyway; spare the updates
                        now = time.monotonic()
                        if now - speed_mark[0] >= 1.0:
                            fields["sps"] = f"{(event.step - speed_mark[1]) / (now - speed_mark[0]):.0f}"
                            speed_mark = (now, event.step)
                        fields.update(eps=f"{event.epsilon:.3f}", frames=event.frames)
                        progress.update(task, completed=event.step if by_steps else None, **fields)
                elif isinstance(event, EpisodeEvent):
                    log.write(event, session.wall_time())
                    fields.update(reward=_fmt(event.total_reward, ".1f"), eps=f"{event.epsilon:.3f}",
                                  frames=event.frames)
                    progress.update(task, completed=event.step if by_steps else event.episode,
                                    **fields)
                    if not console.is_terminal and event.episode % config.log_interval == 0:
                        # No live bar without a terminal (CI, nohup, a pipe): a line now and then.
                        console.print(f"episode {event.episode} · step {event.step} · reward "
                                      f"{event.total_reward:g} · loss {_fmt(event.mean_loss)} · "
                                      f"ε {event.epsilon:.3f} · frames {event.frames}",
                                      highlight=False)
                elif isinstance(event, EvalEvent):
                    if eval_log is not None:
                        eval_log.write(event, session.wall_time())
                    wins = sum(r > 0 for r in event.returns)
                    console.print(f"evaluation at step {event.step}: mean return {event.mean:.2f} ± "
                                  f"{event.std:.2f} over {len(event.returns)} episodes at ε = "
                                  f"{event.epsilon:g} ({wins} won, {len(event.returns) - wins} not; "
                                  f"{event.seconds:.0f} s)", highlight=False)
                elif isinstance(event, FillEvent):
                    if fill_task is None:
                        fill_task = progress.add_task("fill", total=event.target, **fields)
                    progress.update(fill_task, completed=event.done)
                elif isinstance(event, SaveEvent):
                    best_saves += event.kind == "best"
                    if event.kind == "last":
                        last_saved[0] = event.step
                    if event.kind == "last" and metrics_path.stat().st_size > 0:
                        _plot(plot_metrics, metrics_path, png_path, config.preset)
    except OSError as exc:  # a full disk, a folder gone: say what is kept
        where = exc.filename or run_dir
        kept = (f"{run_dir / 'last'} from step {last_saved[0]} is kept; free the space and "
                f"continue with: palace train --resume {run_dir}" if last_saved[0] is not None
                else "nothing was saved yet")
        raise PalaceError(f"{where}: {exc.strerror or exc} at step {agent.step}; {kept}") from None
    if eval_log is not None:
        eval_log.close()
    _plot(plot_metrics, metrics_path, png_path, config.preset)
    session.close()
    elapsed = time.monotonic() - started
    if config.eval_interval > 0:
        best = (f"best evaluation mean {session.best_mean_return:.2f} in {run_dir / 'best'}"
                if best_saves or (run_dir / "best").exists()
                else f"no `best` yet (written at the first evaluation, step "
                     f"{config.eval_interval})")
    else:
        best = (f"best mean return {session.best_mean_return:.1f} (last "
                f"{len(session.recent_returns)} episodes) in {run_dir / 'best'}"
                if best_saves or (run_dir / "best").exists()
                else f"no `best` yet (written from episode {config.checkpoint_min_episodes})")
    print(f"{agent.step} steps, {session.finished_episodes} episodes, {elapsed:.1f} s; {best}",
          flush=True)
    if stop.requested:
        print(f"stopped by Ctrl-C; saved {run_dir / 'last'}. Continue with: "
              f"palace train --resume {run_dir}", flush=True)
        return 130
    print(f"saved {run_dir / 'last'}, {metrics_path.name}, {png_path.name}", flush=True)
    return 0


def _plot(plot_metrics: Any, csv_path: Path, png_path: Path, title: str) -> None:
    # No episode finished yet (a tiny --steps budget): there is nothing to draw.
    with open(csv_path, encoding="utf-8") as f:
        if sum(1 for _ in f) < 2:
            return
    plot_metrics(csv_path, png_path, title=f"palace train: {title}")
