"""What a grader returns: the Grade of one answer, AskAgain for what is not an answer, and
the rating a verdict preselects."""

from __future__ import annotations

from dataclasses import dataclass, field

from palace.review.answers import Verdict

SUGGESTED_RATING: dict[str, int] = {"wrong": 1, "close": 1, "right": 3}
TRAP_NOTE = "that is the confusion this prompt tests: see the story"


class AskAgain(ValueError):
    """What was typed is not an answer to this prompt (a letter that is not an option, an
    ambiguous start of two options): ask again, grade nothing."""


@dataclass(frozen=True)
class Grade:
    """The outcome of grading one answer.

    `diff` is a sequence of (op, text) with op "=" (same), "-" (expected but missing), "+"
    (typed but not expected), set for near misses so the screen can show what differed.
    """

    verdict: Verdict
    expected: str
    detail: str = ""
    credit: float = 0.0
    diff: tuple[tuple[str, str], ...] = field(default=())
    overridden: bool = False  # the learner pressed "I was right"

    @property
    def right(self) -> bool:
        return self.verdict == "right"

    @property
    def suggested_rating(self) -> int:
        """The fsrs rating the screen preselects: right ⇒ Good, anything else ⇒ Again."""
        return SUGGESTED_RATING[self.verdict]

