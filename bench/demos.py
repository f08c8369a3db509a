"""Time every registered demo of every room with its defaults: one line per demo.

    python bench/demos.py [--repeats 5] [--room stone]

Each demo runs once to warm up (imports, cached environments), then `--repeats` times; the line
shows the median and whether it is under the 1 s bar (an experiment answers within a second).
A demo that fails prints its error instead of a time. Always exits 0: it prints figures, it does not judge them.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout

BAR_S = 1.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per demo (default 5)")
    parser.add_argument("--room", help="only this room (id)")
    args = parser.parse_args(argv)

    import torch

    from palace.demos import room_modules
    from palace.demos.base import room_demos

    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; "
          f"{args.repeats} warm runs per demo, median; bar {BAR_S:.1f} s")
    slow = total = 0
    for room_id, module in room_modules().items():
        if args.room and room_id != args.room:
            continue
        try:
            demos = room_demos(room_id)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            print(f"{room_id:16} (no demos yet: {module} does not exist)")
            continue
        for demo in demos:
            total += 1
            try:
                demo.run()  # warm-up
                times = []
                for _ in range(max(1, args.repeats)):
                    started = time.perf_counter()
                    demo.run()
                    times.append(time.perf_counter() - started)
            except Exception as exc:  # report and go on: one broken demo must not hide the rest
                print(f"{room_id:16} {demo.name:26} FAILED {type(exc).__name__}: {exc}")
                slow += 1
                continue
            median = statistics.median(times)
            verdict = "ok" if median < BAR_S else "SLOW"
            slow += verdict == "SLOW"
            print(f"{room_id:16} {demo.name:26} {median * 1000:8.1f} ms  "
                  f"(min {min(times) * 1000:.1f}, max {max(times) * 1000:.1f})  {verdict}")
    print(f"{total} demos, {total - slow} under {BAR_S:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
