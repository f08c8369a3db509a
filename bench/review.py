"""Review speed: rating + commit time, and stats over 10,000 reviews (prints figures).

    python bench/review.py [--reviews 10000] [--prompts 226]

Targets: one rating (fsrs + SQLite transaction + COMMIT) under 10 ms; stats for
10,000 reviews under 300 ms. Runs in a throw-away data folder; real fsrs, real SQLite (WAL).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from datetime import timedelta


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reviews", type=int, default=10_000)
    parser.add_argument("--prompts", type=int, default=226, help="prompts in the history")
    args = parser.parse_args()

    from palace import paths

    paths.set_data_dir(tempfile.mkdtemp(prefix="palace-bench-"))
    from palace.content import load_palace
    from palace.review import scheduler, store
    from palace.review.progress import room_progress
    from palace.review.stats import compute_stats

    palace = load_palace()
    prompt_ids = [p.id for p in palace.prompts()][: args.prompts]
    conn = store.connect()
    sched = scheduler.make_scheduler(conn)

    # A history spread over a year: each prompt reviewed in turn, with real fsrs states.
    start = scheduler.now_utc() - timedelta(days=365)
    step = timedelta(days=365) / args.reviews
    timings = []
    for i in range(args.reviews):
        prompt_id = prompt_ids[i % len(prompt_ids)]
        rating = 1 if i % 7 == 0 else 3
        t0 = time.perf_counter()
        scheduler.rate(conn, sched, prompt_id, rating, answer="some answer", verdict="right",
                       duration_ms=4000, when=start + i * step)
        timings.append((time.perf_counter() - t0) * 1000)
    print(f"rating + commit ({args.reviews} ratings, WAL, synchronous=NORMAL): "
          f"median {statistics.median(timings):.2f} ms, p95 {percentile(timings, 0.95):.2f} ms, "
          f"max {max(timings):.2f} ms  (target < 10 ms)")

    stats_times = []
    for _ in range(5):
        t0 = time.perf_counter()
        stats = compute_stats(palace, conn)
        stats_times.append((time.perf_counter() - t0) * 1000)
    print(f"stats over {stats.total_reviews} reviews of {len(prompt_ids)} prompts: "
          f"median {statistics.median(stats_times):.1f} ms, max {max(stats_times):.1f} ms  "
          "(target < 300 ms)")

    t0 = time.perf_counter()
    session_conn = store.connect()  # includes the read-only inspection and integrity_check
    open_ms = (time.perf_counter() - t0) * 1000
    t0 = time.perf_counter()
    room_progress(palace, session_conn)
    progress_ms = (time.perf_counter() - t0) * 1000
    print(f"open + integrity_check: {open_ms:.1f} ms; room_progress for the map: "
          f"{progress_ms:.1f} ms")
    size = store.db_path().stat().st_size
    print(f"database: {size / 1024:.0f} KiB at {store.db_path()}")


if __name__ == "__main__":
    main()
