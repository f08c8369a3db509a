"""`palace check` on fixture folders: a clean one, a broken one whose every expected error is
marked in the file itself (`# expect: text` on the line that must be reported), and bad TOML."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from palace.check import check_content
from palace.cli import main
from palace.content import ContentError, clear_cache, load_palace

FIXTURES = Path(__file__).parent / "fixtures"
GOOD, BROKEN, BAD_TOML = FIXTURES / "content_good", FIXTURES / "content_broken", FIXTURES / "content_bad_toml"


@pytest.fixture(autouse=True)
def fixture_code(monkeypatch):
    """The fixtures' code, demo and predict references point into content_code/fixture_code.py."""
    monkeypatch.syspath_prepend(str(FIXTURES / "content_code"))
    # fixture_code is a test module, not one of the project's packages: allow it here only.
    monkeypatch.setattr("palace.content.CODE_PACKAGES", ("dqn", "palace", "fixture_code"))
    clear_cache()
    yield
    clear_cache()


def expected_markers(root: Path) -> set[tuple[str, int, str]]:
    marks = set()
    for path in sorted(root.rglob("*.toml")):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            m = re.search(r"# expect: (.*)$", line)
            if m:
                for text in m.group(1).split(" | "):
                    marks.add((path.name, number, text.strip()))
    return marks


def test_good_fixture_is_clean() -> None:
    report = check_content(GOOD)
    assert [str(i) for i in report.issues] == []
    assert report.summary() == "1 room, 6 cards, 18 prompts: ok"


def test_broken_fixture_reports_each_marked_error_at_its_line_and_nothing_else() -> None:
    report = check_content(BROKEN)
    marks = expected_markers(BROKEN)
    assert len(marks) > 30
    found = [(Path(i.path).name, i.line, i.message) for i in report.issues]
    missing = [m for m in marks if not any(f[:2] == m[:2] and m[2] in f[2] for f in found)]
    unexpected = [f for f in found if not any(f[:2] == m[:2] and m[2] in f[2] for m in marks)]
    assert missing == [], f"not reported: {missing}"
    assert unexpected == [], f"reported but not marked: {unexpected}"


def test_issues_print_as_file_line_message() -> None:
    report = check_content(BROKEN)
    for issue in report.issues:
        assert re.fullmatch(r"\S+\.toml:\d+: .+", str(issue)), str(issue)
    assert report.summary().endswith(f": {len(report.issues)} errors")


def test_bad_toml_names_file_and_line() -> None:
    report = check_content(BAD_TOML)
    assert [(Path(i.path).name, i.line) for i in report.issues] == [("alpha.toml", 10)]
    assert "TOML syntax error" in report.issues[0].message
    with pytest.raises(ContentError, match=r"alpha\.toml:10: TOML syntax error"):
        load_palace(BAD_TOML)


def test_every_prompt_kind_must_be_used(tmp_path: Path) -> None:
    root = tmp_path / "content"
    shutil.copytree(GOOD, root)
    room = root / "rooms" / "alpha.toml"
    text = room.read_text(encoding="utf-8").replace('kind = "peg"', 'kind = "recall"')
    room.write_text(text.replace('number = "84"\n  direction = "to_word"', 'answers = ["x"]'))
    messages = [i.message for i in check_content(root).issues]
    assert messages == ["prompt kind never used: peg"]


def test_cli_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "--content", str(GOOD)]) == 0
    assert capsys.readouterr().out.strip().endswith("18 prompts: ok")
    assert main(["check", "--content", str(BROKEN)]) == 1
    captured = capsys.readouterr()
    assert "alpha.toml:79: prompt alpha.drift.gone: cloze fragment" in captured.out
    assert captured.err.strip().endswith("errors")
    assert main(["check", "--content", str(FIXTURES / "nowhere")]) == 2
    assert "not a content folder" in capsys.readouterr().err


def test_slow_predict_functions_are_noted_not_failed(monkeypatch, capsys) -> None:
    import palace.check

    monkeypatch.setattr(palace.check, "SLOW_PREDICT_S", 0.0)  # every call counts as slow
    report = check_content(GOOD)
    assert report.ok and {ref for ref, _ in report.slow} == {"fixture_code:answer"}
    assert main(["check", "--content", str(GOOD)]) == 0
    assert "note: predict fixture_code:answer took" in capsys.readouterr().err


@pytest.mark.slow  # a fresh Python process: torch's first optimizer is only first there
def test_the_engines_start_before_predicts_are_timed_first_optimizer_included() -> None:
    """torch imports its compiler (seconds of CPU) when the first optimizer is built; `palace
    check` pays that before it times a predict, so no training predict is noted slow for it."""
    import subprocess
    import sys

    code = ("import sys; from pathlib import Path; from palace.check import _Checker\n"
            "_Checker(Path('.'), []).import_engines()\n"
            "print('torch._dynamo' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True"]
