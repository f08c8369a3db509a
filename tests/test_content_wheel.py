"""Content ships inside the wheel: build it, install it outside the checkout, run `palace check`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).parent / "fixtures"


def _run(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=240)


def _local_setuptools_can_build() -> bool:
    """Whether this environment's setuptools builds the wheel itself (fast, offline): it needs
    pyproject's setuptools>=69 and bdist_wheel (built in from 70.1, else the `wheel` package).
    A fresh venv's bundled setuptools 65 cannot, so pip then builds in an isolated env."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        major, minor = (int(part) for part in version("setuptools").split(".")[:2])
    except (PackageNotFoundError, ValueError):
        return False
    if (major, minor) >= (70, 1):
        return True
    try:
        version("wheel")
    except PackageNotFoundError:
        return False
    return major >= 69


@pytest.mark.slow
def test_installed_wheel_finds_its_own_content(tmp_path: Path) -> None:
    # Build from a copy, so the shared checkout gets no build/ or egg-info; its content/ is the
    # clean fixture (the real rooms are still being written), which makes the expected output exact.
    src = tmp_path / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    for package in ("dqn", "palace"):
        shutil.copytree(REPO / package, src / package, ignore=ignore)
    shutil.copytree(FIXTURES / "content_good", src / "content", ignore=ignore)
    isolation = ["--no-build-isolation"] if _local_setuptools_can_build() else []
    built = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation,
                  "--quiet", "-w", str(tmp_path / "dist"), str(src)], cwd=tmp_path)
    assert built.returncode == 0, built.stderr
    wheel = next((tmp_path / "dist").glob("dqn_palace-*.whl"))
    site = tmp_path / "site"
    installed = _run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet",
                      "--target", str(site), str(wheel)], cwd=tmp_path)
    assert installed.returncode == 0, installed.stderr
    assert (site / "palace" / "_content" / "rooms" / "alpha.toml").is_file()
    assert (site / "palace" / "_content" / "major.toml").is_file()

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(FIXTURES / "content_code")])}
    where = _run([sys.executable, "-c", "import palace, palace.content as c; "
                  "print(palace.__file__); print(c.content_root())"], cwd=elsewhere, env=env)
    assert where.returncode == 0, where.stderr
    package_file, root = where.stdout.split()
    assert Path(package_file).is_relative_to(site)
    assert Path(root) == site / "palace" / "_content"

    # The fixture's cards name code in the test module fixture_code, outside the project's
    # packages, which content may not name: allow it in this one process, as the fixture
    # tests do with monkeypatch.
    checked = _run([sys.executable, "-c", "import sys, palace.content as c; "
                    "c.CODE_PACKAGES = (*c.CODE_PACKAGES, 'fixture_code'); "
                    "from palace.cli import main; sys.exit(main(['check']))"],
                   cwd=elsewhere, env=env)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert checked.stdout.strip() == "1 room, 6 cards, 18 prompts: ok"
