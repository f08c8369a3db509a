"""Hostile content: a content folder from elsewhere may not run code or read outside itself.

`palace check --content DIR` imports nothing outside the project's packages (dqn., palace.),
calls no compute that is not a function of its own module, and refuses an id that would build
a path outside the folder; each refusal is a `file:line: message` and a non-zero exit.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

from palace.cli import main
from palace.content import clear_cache, load_palace, ref_problem

FIXTURES = Path(__file__).parent / "fixtures"
GOOD = FIXTURES / "content_good"


@pytest.fixture
def planted(tmp_path, monkeypatch):
    """A module on sys.path whose import (or call) would leave a marker file: proof it ran."""
    marker = tmp_path / "ran"
    code = tmp_path / "code"
    code.mkdir()
    (code / "evil_mod.py").write_text(
        "from pathlib import Path\n"
        f"Path({str(marker)!r}).write_text('imported')\n"
        "def run():\n"
        f"    Path({str(marker)!r}).write_text('called')\n"
        "    return 1\n", encoding="utf-8")
    monkeypatch.syspath_prepend(str(code))
    monkeypatch.syspath_prepend(str(FIXTURES / "content_code"))
    # The fixture's own test module is allowed here, as in the other content tests; evil_mod
    # is not, so it is the only code refused.
    monkeypatch.setattr("palace.content.CODE_PACKAGES", ("dqn", "palace", "fixture_code"))
    monkeypatch.delitem(sys.modules, "evil_mod", raising=False)
    clear_cache()
    yield marker
    clear_cache()


def _content(tmp_path: Path, replace: dict[str, str]) -> Path:
    root = tmp_path / "content"
    shutil.copytree(GOOD, root)
    room = root / "rooms" / "alpha.toml"
    text = room.read_text(encoding="utf-8")
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new, 1)
    room.write_text(text, encoding="utf-8")
    return root


def _check(root: Path, capsys) -> tuple[int, list[str]]:
    code = main(["check", "--content", str(root)])
    captured = capsys.readouterr()
    return code, (captured.out + captured.err).splitlines()


@pytest.mark.parametrize("field, old, new", [
    ("compute", 'compute = "fixture_code:answer"', 'compute = "evil_mod:run"'),
    ("code", '"fixture_code:DISCOUNTS"]', '"evil_mod:run"]'),
    ("demo", 'demo = "fixture_code:tiny"', 'demo = "evil_mod:run"'),
    ("compute", 'compute = "fixture_code:answer"', 'compute = "tempfile:mkdtemp"'),
])
def test_code_outside_the_project_is_never_imported_or_called(tmp_path, planted, capsys,
                                                               field, old, new):
    root = _content(tmp_path, {old: new})
    line_no = next(n for n, text in enumerate(
        (root / "rooms" / "alpha.toml").read_text(encoding="utf-8").splitlines(), 1) if new in text)
    code, lines = _check(root, capsys)
    assert code != 0
    ref = new.split('"')[1]
    refused = [line for line in lines if "only name code in the project's own packages" in line]
    assert len(refused) == 1, lines  # the one planted reference, nothing else
    assert refused[0].startswith(f"{root / 'rooms' / 'alpha.toml'}:{line_no}: ") \
        or f"alpha.toml:{line_no}: " in refused[0]
    assert f"{field} {ref!r}" in refused[0] and "nothing was imported" in refused[0]
    assert not planted.exists()  # nothing was imported, nothing was called
    assert "error" in lines[-1] and "ok" not in lines[-1]


def test_loading_refuses_foreign_code_too(tmp_path, planted):
    from palace.content import ContentError

    root = _content(tmp_path, {'compute = "fixture_code:answer"': 'compute = "evil_mod:run"'})
    with pytest.raises(ContentError, match="only name code in the project's own packages"):
        load_palace(root)
    assert not planted.exists()


def test_a_compute_imported_into_a_project_module_is_not_called(tmp_path, planted, capsys):
    # palace.content imports `re`; re.purge is callable with no arguments but is not
    # palace.content's own function: it is refused before it is called.
    root = _content(tmp_path, {'compute = "fixture_code:answer"':
                               'compute = "palace.content:re.purge"'})
    code, lines = _check(root, capsys)
    assert code != 0
    assert any("is not a function defined in palace.content" in line for line in lines)


@pytest.mark.parametrize("ref, problem", [
    ("palace.__main__:x", "dunder"),
    ("dqn.agent:AgentDQN.__init__", None),
    ("os:system", "project's own packages"),
    (".relative:x", "form"),
    ("dqn.agent", "form"),
    ("dqn.agent:a b", "form"),
    ("palace.predictions.stone:one_bellman_target", None),
])
def test_ref_allow_list(ref, problem):
    found = ref_problem(ref)
    assert (found is None) if problem is None else (problem in found)


@pytest.mark.parametrize("room_id", ["../../etc/x", "../outside", "/etc/passwd", "Alpha",
                                     "a/b"])
def test_a_room_id_is_checked_before_a_path_is_built(tmp_path, planted, capsys, room_id):
    root = tmp_path / "deep" / "content"
    shutil.copytree(GOOD, root)
    # A readable room waiting where the id would lead: it must not be read.
    outside = (root / "rooms" / f"{room_id}.toml")
    if not room_id.startswith("/"):
        outside.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(root / "rooms" / "alpha.toml", outside)
    (root / "palace.toml").write_text(f'title = "T"\nrooms = ["alpha", "{room_id}"]\n',
                                      encoding="utf-8")
    code, lines = _check(root, capsys)
    assert code != 0
    assert any(f"room id {room_id!r} must be a lowercase slug" in line
               and "palace.toml:2" in line for line in lines)
