"""Content ships inside the wheel: build it, install it outside the checkout, run `palace check`."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from wheel_support import build_wheel

REPO = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).parent / "fixtures"


def _run(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=240)


@pytest.mark.slow
def test_installed_wheel_finds_its_own_content(tmp_path: Path) -> None:
    # Built from a copy (wheel_support), so the shared checkout gets no build/ or egg-info; its
    # content/ is the clean fixture, which makes the expected output exact.
    wheel = build_wheel(tmp_path, REPO, FIXTURES / "content_good")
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
