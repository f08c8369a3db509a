"""Where the test suite's time goes, as process CPU time per test phase (a pytest plugin).

On a loaded machine wall times say little; CPU time per setup, call and teardown (plus the CPU
of child processes a test waited for) and the collection's CPU show what each test costs:

    PYTHONPATH=bench PYTEST_CPU_OUT=cpu.json pytest -q -m "not slow" -p no:randomly -p pytest_cpu
    python bench/pytest_cpu.py cpu.json            # per file and the 40 costliest tests

With pytest-xdist (`-n 2`) each worker writes its own file: cpu.json.gw0, cpu.json.gw1.
"""

from __future__ import annotations

import collections
import json
import os
import resource
import sys
import time

import pytest

_tests: dict[str, dict[str, list[float]]] = {}
_collection: dict[str, float] = {}


def _now() -> tuple[float, float, float]:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time(), time.perf_counter(), children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_collection(session):
    start = _now()
    yield
    end = _now()
    _collection.update(cpu=end[0] - start[0], wall=end[1] - start[1], child=end[2] - start[2])


def _phase(name: str):
    @pytest.hookimpl(hookwrapper=True)
    def hook(item, *args, **kwargs):
        start = _now()
        yield
        end = _now()
        _tests.setdefault(item.nodeid, {})[name] = [b - a for a, b in zip(start, end, strict=True)]
    return hook


pytest_runtest_setup = _phase("setup")
pytest_runtest_call = _phase("call")
pytest_runtest_teardown = _phase("teardown")


def pytest_sessionfinish(session):
    out = os.environ.get("PYTEST_CPU_OUT")
    if not out:
        return
    if os.environ.get("PYTEST_XDIST_WORKER"):
        out = f"{out}.{os.environ['PYTEST_XDIST_WORKER']}"
    with open(out, "w", encoding="utf-8") as f:
        json.dump({"collection": _collection, "tests": _tests, "cpu_total": time.process_time()}, f)


def _cost(phases: dict[str, list[float]], index: int) -> float:
    return sum(phases.get(p, [0.0, 0.0, 0.0])[index] for p in ("setup", "call", "teardown"))


def main(path: str, top: int = 40) -> None:
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    tests = data["tests"]
    print(f"process CPU {data['cpu_total']:.1f} s; collection CPU {data['collection']['cpu']:.2f} s")
    print(f"{len(tests)} tests: {sum(_cost(p, 0) for p in tests.values()):.1f} CPU-s, children "
          f"{sum(_cost(p, 2) for p in tests.values()):.1f} CPU-s")
    files: dict[str, list[float]] = collections.defaultdict(lambda: [0.0, 0.0, 0])
    for nodeid, phases in tests.items():
        row = files[nodeid.split("::")[0]]
        row[0] += _cost(phases, 0)
        row[1] += _cost(phases, 2)
        row[2] += 1
    print("\n   CPU  child     n  file")
    for name, (cpu, child, n) in sorted(files.items(), key=lambda kv: -(kv[1][0] + kv[1][1])):
        print(f"{cpu:6.2f} {child:6.2f} {n:5d}  {name}")
    print("\n   CPU  child  setup/call/teardown  test")
    ranked = sorted(tests.items(), key=lambda kv: -(_cost(kv[1], 0) + _cost(kv[1], 2)))
    for nodeid, phases in ranked[:top]:
        split = "/".join(f"{phases.get(p, [0.0])[0]:.2f}" for p in ("setup", "call", "teardown"))
        print(f"{_cost(phases, 0):6.2f} {_cost(phases, 2):6.2f}  {split:>19}  {nodeid}")


if __name__ == "__main__":
    main(sys.argv[1], *(int(a) for a in sys.argv[2:3]))
