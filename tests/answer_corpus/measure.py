"""Grade the whole answer corpus and print the fairness figures.

    python tests/answer_corpus/measure.py            # the graders of this checkout
    python tests/answer_corpus/measure.py --list     # and every unfair verdict
    python tests/answer_corpus/measure.py --only heldout-2.toml   # one batch file alone

Right answers rejected (graded close, wrong or asked again), wrong answers accepted (graded
right), wrong answers given a "close". The figures in the review issue's closing note come from
this script; to measure an older checkout, run it with that checkout's `palace` first on
PYTHONPATH (the corpus is read from this file's folder).
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

from palace.content import load_palace
from palace.major import load_major, word_to_number
from palace.review import graders


def main() -> int:
    show = "--list" in sys.argv
    only = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv[:-1] else None
    palace = load_palace()
    cases: dict[str, dict] = {}
    paths = sorted(Path(__file__).parent.glob("*.toml"))
    if only is not None:
        paths = [path for path in paths if path.name == Path(only).name]
        if not paths:
            print(f"measure.py: no corpus file {only!r} in {Path(__file__).parent}")
            return 2
    for path in paths:  # a prompt in several files (a held-out batch) gets all their answers
        for case in tomllib.loads(path.read_text(encoding="utf-8"))["case"]:
            merged = cases.setdefault(case["prompt"], {"prompt": case["prompt"]})
            for want in ("right", "wrong", "close", "ask"):
                merged.setdefault(want, []).extend(case.get(want, []))
    counts = {"right": 0, "right rejected": 0, "wrong": 0, "wrong accepted": 0, "wrong close": 0,
              "close": 0, "close missed": 0, "ask": 0, "ask missed": 0, "right graded wrong": 0,
              "right asked again": 0, "right close": 0, "wrong asked again": 0}
    for prompt in palace.prompts():
        case = cases.get(prompt.id)
        if case is None:
            continue
        context: dict = {}
        if prompt.kind == "peg":
            context = {"palace_word": load_major().peg(prompt.number),
                       "word_to_number": word_to_number}
        elif prompt.kind == "predict":
            from palace.live_code import compute_prediction

            context = {"expected_value": compute_prediction(prompt)}
        elif prompt.kind == "cloze":  # the live source, read once per prompt as the screen does
            from palace.review.kinds import cloze

            if hasattr(cloze, "grade_context"):  # older graders read it for every answer
                context = cloze.grade_context(prompt)
        for want in ("right", "wrong", "close", "ask"):
            for text in case[want]:
                try:
                    got = graders.grade(prompt, text, **context).verdict
                except getattr(graders, "AskAgain", ()):  # older graders have none
                    got = "ask"
                except Exception as exc:  # a grader bug (or an older grader's own exception)
                    got = type(exc).__name__
                counts[want] += 1
                unfair = got != want
                if want == "right" and got != "right":
                    counts["right rejected"] += 1
                    counts[{"ask": "right asked again", "close": "right close"}.get(
                        got, "right graded wrong")] += 1
                elif want == "wrong" and got == "right":
                    counts["wrong accepted"] += 1
                elif want == "wrong" and got == "close":
                    counts["wrong close"] += 1
                elif want == "wrong" and got == "ask":
                    counts["wrong asked again"] += 1
                elif want == "close" and got != "close":
                    counts["close missed"] += 1
                elif want == "ask" and got != "ask":
                    counts["ask missed"] += 1
                if unfair and show:
                    print(f"{prompt.id}: {text!r} should be {want}, graded {got}")
    right, wrong = counts["right"], counts["wrong"]
    print(f"{len(cases)} prompts, {right} right and {wrong} wrong answers")
    print(f"right answers rejected: {counts['right rejected']} "
          f"({counts['right rejected'] / max(right, 1):.1%}): graded wrong "
          f"{counts['right graded wrong']}, asked again {counts['right asked again']}, "
          f"close {counts['right close']}")
    print(f"wrong answers accepted: {counts['wrong accepted']}; "
          f"given a close: {counts['wrong close']}; asked again: {counts['wrong asked again']}")
    print(f"spelling slips not graded close: {counts['close missed']} of {counts['close']}")
    print(f"unclear answers not asked again: {counts['ask missed']} of {counts['ask']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
