"""What the wheel carries: every package of the source tree is declared in pyproject.toml.

pyproject.toml lists its packages by hand (content/ is mapped in as `palace._content`), so a new
subpackage that is not added there is missing from an installed palace (an ImportError at start
that no test of the checkout would see). This finds it in a second instead of in a wheel build.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_every_package_in_the_source_tree_is_in_the_wheel():
    declared = set(tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
                   ["tool"]["setuptools"]["packages"])
    found = {".".join(init.parent.relative_to(REPO).parts)
             for top in ("dqn", "palace") for init in (REPO / top).rglob("__init__.py")}
    assert found - declared == set(), "add these to [tool.setuptools] packages in pyproject.toml"
    assert {p for p in declared - found if not p.startswith("palace._content")} == set(), \
        "pyproject.toml declares packages that do not exist"
