"""Build the project's wheel from a copy of the checkout (so the checkout gets no build/ or
egg-info), for the tests that install it somewhere else."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path


def local_setuptools_can_build() -> bool:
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


def build_wheel(tmp_path: Path, repo: Path, content: Path | None = None) -> Path:
    """The wheel of `repo`'s dqn and palace with `content` (default: the repo's own) as its
    cards, built under tmp_path; returns the .whl path."""
    src = tmp_path / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(repo / name, src / name)
    for package in ("dqn", "palace"):
        shutil.copytree(repo / package, src / package, ignore=ignore)
    shutil.copytree(content or repo / "content", src / "content", ignore=ignore)
    isolation = ["--no-build-isolation"] if local_setuptools_can_build() else []
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation,
                            "--quiet", "-w", str(tmp_path / "dist"), str(src)], cwd=tmp_path,
                           capture_output=True, text=True, timeout=240)
    assert built.returncode == 0, built.stderr
    return next((tmp_path / "dist").glob("dqn_palace-*.whl"))
