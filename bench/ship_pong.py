"""Ship a finished Pong run with the palace, or print its figures (docs/RESULTS.md's numbers).

    python bench/ship_pong.py ~/runs/pong            # the figures only
    python bench/ship_pong.py ~/runs/pong --ship     # and put it in the package

`--ship` writes the run's `best` as `palace/agents/pong.pt` (weights only, half precision, via
`palace export-agent`), copies `config.json`, `metrics.csv`, `eval.csv` and `metrics.png` to
`palace/agents/pong-run/`. The Stone Shaper's card about the agent
(`stone-shaper.living-statue`) and its tests (tests/test_shipped_agent.py) came with the first
shipped agent and stay; every figure the palace shows about the run is computed from those files
(palace/shipped.py), so a newer run ships by this command alone.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

RUN_FILES = ("config.json", "metrics.csv", "eval.csv", "metrics.png")


def figures(run: Path) -> None:
    from palace.runlog import read_eval
    from palace.shipped import NATURE_SCORE, summarise

    summary = summarise(run)
    print(f"run {run}: {summary.steps:,} agent steps, {summary.episodes} games, "
          f"{summary.hours:.2f} h on its clock ({summary.steps_per_second:.1f} steps/s overall, "
          "evaluations included)")
    print(f"training return, {summary.window}-game moving average: passes 0 at "
          f"{_at(summary.steps_to_zero)}, +18 at {_at(summary.steps_to_18)}"
          + (f" ({summary.hours_to_18:.2f} h)" if summary.hours_to_18 is not None else ""))
    print(f"best evaluation: {summary.eval_mean:+.2f} ± {summary.eval_std:.2f} at step "
          f"{summary.eval_step:,} ({summary.eval_wins}/{summary.eval_games} games won, "
          f"ε = {summary.eval_epsilon:g}); first evaluation ≥ +18 at "
          f"{_at(summary.eval_steps_to_18)}; Nature DQN {NATURE_SCORE}")
    evals = read_eval(run / "eval.csv")
    print("| step | evaluation mean ± std | games won | hours |")
    print("|---|---|---|---|")
    for step, mean, std, wins, losses, wall in zip(evals["step"], evals["mean_return"],
                                                   evals["std_return"], evals["wins"],
                                                   evals["losses"], evals["wall_time"], strict=True):
        print(f"| {int(step):,} | {mean:+.1f} ± {std:.1f} | {int(wins)}/{int(wins + losses)} | "
              f"{wall / 3600:.2f} |")


def _at(step: int | None) -> str:
    return "not yet" if step is None else f"step {step:,}"


def ship(run: Path, checkpoint: str) -> None:
    from palace.cli import main
    from palace.shipped import AGENTS, RUN_DIR

    RUN_DIR.mkdir(parents=True, exist_ok=True)
    code = main(["export-agent", str(run / checkpoint), str(AGENTS / "pong.pt")])
    if code != 0:
        raise SystemExit(code)
    for name in RUN_FILES:
        shutil.copyfile(run / name, RUN_DIR / name)
        print(f"copied {name} ({(RUN_DIR / name).stat().st_size / 1e3:.0f} kB)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="the run folder (palace train --run-dir)")
    parser.add_argument("--ship", action="store_true", help="put the run into the package")
    parser.add_argument("--checkpoint", default="best", help="which checkpoint ships (best)")
    args = parser.parse_args()
    figures(args.run)
    if args.ship:
        ship(args.run, args.checkpoint)


if __name__ == "__main__":
    main()
