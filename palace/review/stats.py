"""Review statistics: due today and a 14-day forecast, reviews per day, true retention,
mastery per room, streak and leeches. Computed with a few SQL queries so 10,000 reviews take
milliseconds; rendered as plain text for `palace stats` (the Stats screen draws the same data).
"""

from __future__ import annotations

import math
import sqlite3
from dataclasses import dataclass, field
from datetime import date, datetime, timedelta
from typing import Any

from fsrs import Card, Scheduler, State

from palace.review import scheduler as sched
from palace.review.session import local_midnight_utc

FORECAST_DAYS = 14
HEATMAP_WEEKS = 26
MATURE_STABILITY_DAYS = 21.0  # a prompt counts as mature once fsrs expects it to last 3 weeks
# A card is mastered when each of its prompts is recalled at this probability or more now and
# each of its Workshop exercises has passed at least once (palace/workshop/progress.py).
MASTERED_RECALL = 0.9


@dataclass
class Stats:
    today: date
    due_today: int
    new_available: int
    forecast: list[int]  # prompts due on today (incl. overdue), tomorrow, … (14 days)
    reviews_per_day: dict[date, int]
    true_retention: float | None
    mature_reviews: int
    mastery: dict[str, float | None]  # room id → mean retrievability (new prompts count 0)
    room_names: dict[str, str]
    streak: int
    leeches: list[tuple[str, int]] = field(default_factory=list)  # (prompt id, lapses)
    total_reviews: int = 0
    cards_mastered: dict[str, tuple[int, int]] = field(default_factory=dict)  # room → (mastered, cards)
    # room → (exercises passed at least once, exercises); rooms without exercises are absent
    workshop: dict[str, tuple[int, int]] = field(default_factory=dict)


def retrievability(scheduler: Scheduler, row: sqlite3.Row | tuple, now: datetime) -> float:
    """fsrs's probability of recall now, for a (state, stability, last_review) row."""
    state, stability, last_review = row
    # A stability of 0, NaN, ∞ or below (a database written before imports were checked, or
    # by hand) has no forgetting curve: count it as forgotten rather than divide by it.
    if stability is None or last_review is None or not isinstance(stability, int | float) \
            or not math.isfinite(stability) or stability <= 0 or state not in (1, 2, 3):
        return 0.0
    try:
        card = Card(card_id=1, state=State(state), stability=stability,
                    last_review=sched.from_text(last_review), due=now)
        value = float(scheduler.get_card_retrievability(card, now))
    except (ValueError, TypeError, OverflowError, ZeroDivisionError):
        return 0.0
    return value if math.isfinite(value) else 0.0


def compute_stats(palace: Any, conn: sqlite3.Connection, now: datetime | None = None) -> Stats:
    now = sched.now_utc() if now is None else now
    scheduler = sched.make_scheduler(conn)
    midnight = local_midnight_utc(now)
    today = midnight.date()
    prompts = list(palace.prompts())
    current = {p.id: p for p in prompts}
    rows = {r[0]: r for r in conn.execute(
        "SELECT prompt_id, due, state, stability, last_review, lapses FROM prompt_state")}

    forecast = [0] * FORECAST_DAYS
    day_ends = [sched.to_text(midnight + timedelta(days=i + 1)) for i in range(FORECAST_DAYS)]
    mastery_sum: dict[str, float] = {}
    seen_in_room: dict[str, int] = {}
    leeches: list[tuple[str, int]] = []
    recall: dict[str, float] = {}
    for prompt_id, row in rows.items():
        prompt = current.get(prompt_id)
        if prompt is None:
            continue  # a removed prompt keeps its history but no longer counts
        for i, end in enumerate(day_ends):
            if row["due"] < end:
                forecast[i] += 1
                break
        recall[prompt_id] = retrievability(
            scheduler, (row["state"], row["stability"], row["last_review"]), now)
        mastery_sum[prompt.room_id] = mastery_sum.get(prompt.room_id, 0.0) + recall[prompt_id]
        seen_in_room[prompt.room_id] = seen_in_room.get(prompt.room_id, 0) + 1
        if row["lapses"] >= sched.LEECH_LAPSES:
            leeches.append((prompt_id, row["lapses"]))
    leeches.sort(key=lambda item: (-item[1], item[0]))

    from palace.workshop.progress import passed_by_card

    exercises = passed_by_card(palace, conn)
    cards_mastered: dict[str, tuple[int, int]] = {}
    workshop: dict[str, tuple[int, int]] = {}
    mastery: dict[str, float | None] = {}
    room_names: dict[str, str] = {}
    for room in palace.rooms:
        cards_mastered[room.id] = (sum(card_mastered(card, recall, exercises) for card in room.cards),
                                   len(room.cards))
        counts = [exercises[card.id] for card in room.cards if card.id in exercises]
        if counts:
            workshop[room.id] = (sum(c[0] for c in counts), sum(c[1] for c in counts))
        room_names[room.id] = room.name
        total = sum(len(card.prompts) for card in room.cards)
        mastery[room.id] = (mastery_sum.get(room.id, 0.0) / total
                            if total and seen_in_room.get(room.id) else None)

    start = midnight - timedelta(weeks=HEATMAP_WEEKS)
    reviews_per_day = {
        date.fromisoformat(day): count for day, count in conn.execute(
            "SELECT date(substr(reviewed_at, 1, 19), 'localtime') AS day, count(*) FROM reviews "
            "WHERE reviewed_at >= ? GROUP BY day", (sched.to_text(start),))}
    mature_total, mature_kept = conn.execute(
        "SELECT count(*), coalesce(sum(rating > 1), 0) FROM reviews WHERE stability_before >= ?",
        (MATURE_STABILITY_DAYS,)).fetchone()
    total_reviews = conn.execute("SELECT count(*) FROM reviews").fetchone()[0]

    return Stats(
        today=today, due_today=forecast[0],
        new_available=sum(1 for p in prompts if p.id not in rows),
        forecast=forecast, reviews_per_day=reviews_per_day,
        true_retention=mature_kept / mature_total if mature_total else None,
        mature_reviews=mature_total, mastery=mastery, room_names=room_names,
        streak=streak(reviews_per_day, today), leeches=leeches, total_reviews=total_reviews,
        cards_mastered=cards_mastered, workshop=workshop)


def card_mastered(card: Any, recall: dict[str, float],
                  exercises: dict[str, tuple[int, int]]) -> bool:
    """Every prompt recalled at MASTERED_RECALL or more, and every exercise passed once."""
    if not card.prompts and card.id not in exercises:
        return False
    passed, total = exercises.get(card.id, (0, 0))
    return passed == total and all(recall.get(p.id, 0.0) >= MASTERED_RECALL for p in card.prompts)


def mastery_counts(stats: Stats, room_id: str) -> str:
    """'cards 1/7  workshop 2/3' for a room (no workshop part for a room without exercises)."""
    mastered, cards = stats.cards_mastered.get(room_id, (0, 0))
    text = f"cards {mastered}/{cards}"
    if room_id in stats.workshop:
        passed, total = stats.workshop[room_id]
        text += f"  workshop {passed}/{total}"
    return text


def streak(reviews_per_day: dict[date, int], today: date) -> int:
    """Days in a row with at least one review, up to today (today may still be to come)."""
    day = today if reviews_per_day.get(today) else today - timedelta(days=1)
    count = 0
    while reviews_per_day.get(day):
        count += 1
        day -= timedelta(days=1)
    return count


HEAT = " ░▒▓█"


def heat_level(count: int, peak: int) -> int:
    if count <= 0 or peak <= 0:
        return 0
    return min(4, 1 + (count - 1) * 4 // peak)


def heatmap_grid(stats: Stats, weeks: int = HEATMAP_WEEKS) -> list[list[tuple[date, int] | None]]:
    """Seven rows (Mon..Sun) × `weeks` columns of (day, count); None after today."""
    last_monday = stats.today - timedelta(days=stats.today.weekday())
    first = last_monday - timedelta(weeks=weeks - 1)
    grid: list[list[tuple[date, int] | None]] = [[] for _ in range(7)]
    for week in range(weeks):
        for weekday in range(7):
            day = first + timedelta(weeks=week, days=weekday)
            grid[weekday].append(None if day > stats.today
                                 else (day, stats.reviews_per_day.get(day, 0)))
    return grid


def bar(fraction: float, width: int = 20) -> str:
    filled = round(max(0.0, min(1.0, fraction)) * width)
    return "█" * filled + "░" * (width - filled)


def render_text(stats: Stats, weeks: int = HEATMAP_WEEKS) -> str:
    """The whole report as plain text (fits 80 columns)."""
    out = [f"Due today: {stats.due_today}    new prompts not yet seen: {stats.new_available}",
           "", "Due in the next 14 days:"]
    peak = max(stats.forecast) or 1
    for i, count in enumerate(stats.forecast):
        day = stats.today + timedelta(days=i)
        label = "today" if i == 0 else day.strftime("%a %d %b")
        out.append(f"  {label:<10} {count:>4} {'█' * round(40 * count / peak)}")
    out += ["", f"Reviews per day, last {weeks} weeks ({stats.total_reviews} in all):"]
    grid = heatmap_grid(stats, weeks)
    peak_day = max(stats.reviews_per_day.values(), default=0)
    for weekday, row in enumerate(grid):
        cells = "".join(" " if cell is None else (HEAT[heat_level(cell[1], peak_day)]
                                                  if cell[1] else "·") for cell in row)
        out.append(f"  {'MTWTFSS'[weekday]} {cells}")
    out.append(f"    less {HEAT[1:]} more (busiest day: {peak_day})")
    out.append("")
    if stats.true_retention is None:
        out.append("True retention: no mature prompts yet (stability ≥ 21 days)")
    else:
        out.append(f"True retention: {stats.true_retention:.0%} of {stats.mature_reviews} "
                   "reviews of mature prompts were not Again")
    out += ["", "Mastery per room (mean recall probability now · cards mastered · Workshop):"]
    for room_id, value in stats.mastery.items():
        name = stats.room_names.get(room_id, room_id)
        shown = "not started" if value is None else f"{bar(value)} {value:.0%}"
        out.append(f"  {name:<16} {shown:<25} {mastery_counts(stats, room_id)}".rstrip())
    out.append(f"  a card is mastered: each prompt recalled at ≥ {MASTERED_RECALL:.0%} now, "
               "each exercise passed")
    out += ["", f"Streak: {stats.streak} day{'s' if stats.streak != 1 else ''}"]
    if stats.leeches:
        out.append(f"Leeches ({sched.LEECH_LAPSES}+ lapses) — rewrite these stories:")
        out += [f"  {prompt_id}  ({lapses} lapses)" for prompt_id, lapses in stats.leeches]
    else:
        out.append("Leeches: none")
    return "\n".join(out)
