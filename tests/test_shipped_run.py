"""The shipped Pong run as the palace tells it: figures computed from its files, its card's
curves, its {pong_run.*} placeholders and the card key that shows the agent play.

A small run folder written here stands in for palace/agents/pong-run, so these tests say what
the palace does with any run's record, trained or not."""

from __future__ import annotations

from pathlib import Path

import pytest
from pong_agents import write_run
from test_app_support import settle, write_palace


def test_the_summary_finds_when_the_curves_pass_0_and_18(tmp_path):
    from palace.shipped import summarise

    summary = summarise(write_run(tmp_path / "run"), window=5)
    # the 5-game average of game g is g - 24: it reaches 0 at game 24 and +18 at game 42
    assert summary.steps_to_zero == 48_000 and summary.steps_to_18 == 84_000
    assert summary.hours_to_18 == pytest.approx(420 / 3600)
    assert summary.steps == 120_000 and summary.episodes == 60 and summary.evaluations == 6
    # evaluations: 20k → -11, 40k → -1, 60k → +9, 80k → +19, then +20 (the best, first of them)
    assert summary.first_win_step == 60_000 and summary.eval_steps_to_18 == 80_000
    assert (summary.eval_step, summary.eval_mean, summary.eval_wins, summary.eval_games) == \
        (100_000, 20.0, 10, 10)
    assert summary.last_eval_mean == 20.0


def test_a_run_that_never_gets_there_says_not_yet(tmp_path):
    from palace.shipped import summarise

    summary = summarise(write_run(tmp_path / "run", episodes=15), window=5)
    assert summary.steps_to_zero is None and summary.steps_to_18 is None
    assert summary.values()["steps_to_18"] == "not yet"


def test_a_broken_record_is_refused_naming_the_file(tmp_path):
    from palace.shipped import summarise

    run = write_run(tmp_path / "run")
    (run / "eval.csv").write_text("step,score\n1,2\n", encoding="utf-8")
    with pytest.raises(ValueError, match="eval.csv"):
        summarise(run)


@pytest.fixture
def shipped_run(tmp_path, monkeypatch):
    """palace.shipped pointed at a written run; the placeholder cache forgotten before and after."""
    import palace.shipped
    from palace.content import run_values

    run = write_run(tmp_path / "pong-run")
    monkeypatch.setattr(palace.shipped, "RUN_DIR", run)
    run_values.cache_clear()
    yield run
    monkeypatch.undo()
    run_values.cache_clear()


def test_the_cards_experiment_draws_the_runs_curves_from_its_files(shipped_run):
    from palace.demos.base import get_demo
    from palace.demos.blocks import Series, Table, Text

    blocks = get_demo("palace.demos.stone_shaper:shipped_run").run(window="5")
    series = {b.title: b for b in blocks if isinstance(b, Series)}
    evaluation = next(s for title, s in series.items() if title.startswith("evaluation"))
    assert evaluation.x == [20_000.0, 40_000.0, 60_000.0, 80_000.0, 100_000.0, 120_000.0]
    assert evaluation.lines["evaluation mean"][3] == 19.0
    assert evaluation.lines["Nature DQN 18.9"] == [18.9] * 6
    training = next(s for title, s in series.items() if title.startswith("training return"))
    assert training.lines["return per game"][:3] == [-21.0, -20.0, -19.0]
    assert {"mean loss per game", "ε at the end of each game"} <= series.keys()
    table = next(b for b in blocks if isinstance(b, Table))
    assert table.rows[-1] == ["120,000", "+20.0 ± 0.5", "10/10"]
    note = next(b for b in blocks if isinstance(b, Text)).markdown
    assert "passes 0 at step 48,000" in note and "passes +18 at step 84,000" in note


def test_without_a_shipped_run_the_experiment_says_so(tmp_path, monkeypatch):
    import palace.shipped
    from palace.demos.base import DemoParamError, get_demo

    monkeypatch.setattr(palace.shipped, "RUN_DIR", tmp_path / "nothing")
    with pytest.raises(DemoParamError, match="no shipped run"):
        get_demo("palace.demos.stone_shaper:shipped_run").run()


def test_pong_run_placeholders_are_filled_from_the_run(shipped_run):
    from palace.content import fill_placeholders

    text = "best {pong_run.eval_mean:+.1f} at step {pong_run.eval_step:,}; +18 at {pong_run.steps_to_18:,}"
    # the default 20-game average first reaches 18.25 at game 52 (games 33-42 score 11..20,
    # 43-52 score 21 each)
    assert fill_placeholders(text) == "best +20.0 at step 100,000; +18 at 104,000"
    assert fill_placeholders("{pong_run.nature_score}") == "18.9"


def _with_actions(tmp_path: Path, actions: str) -> Path:
    content = write_palace(tmp_path)
    room = content / "rooms" / "stone-shaper.toml"
    text = room.read_text(encoding="utf-8")
    marker = 'id = "stone-shaper.first"\n'
    room.write_text(text.replace(marker, marker + f"actions = {actions}\n"), encoding="utf-8")
    return content


@pytest.mark.slow  # real Pong through a Pilot app
async def test_w_on_a_card_with_the_watch_action_opens_the_agent_playing(tmp_path):
    from palace.app import PalaceApp
    from palace.content import load_palace
    from palace.screens.play import PlayScreen

    app = PalaceApp(load_palace(_with_actions(tmp_path, '["watch"]')))
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_card("stone-shaper.second")
        await settle(app, pilot)
        keys = {key.key for key in app.screen.query("FooterKey")}
        assert "w" not in keys  # a card without the action has no such key
        await pilot.press("w")
        assert not isinstance(app.screen, PlayScreen)
        app.pop_screen()
        app.open_card("stone-shaper.first")
        await settle(app, pilot)
        footer = app.screen.query_one("Footer")
        watch = [key for key in app.screen.query("FooterKey") if key.key == "w"]
        assert watch and footer.region.contains_region(watch[0].region), "w is off the footer"
        await pilot.press("w")
        await pilot.pause()
        assert isinstance(app.screen, PlayScreen) and app.screen.mode == "watch"
        # the shipped agent, not a random policy (the screen falls back, and says so, only when
        # this install has no shipped agent)
        assert app.screen.checkpoint is None
        assert not app.screen.no_agent or app.screen.fallback
        app.screen.workers.cancel_group(app.screen, "pong")


def test_an_unknown_card_action_is_a_content_error(tmp_path):
    from palace.check import check_content

    issues = check_content(_with_actions(tmp_path, '["dance"]')).issues
    assert any("unknown action 'dance'" in issue.message for issue in issues)
