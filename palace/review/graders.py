"""Graders: one per prompt kind, each turns a typed answer into right / close / wrong.

"Close" is for a spelling slip only (a letter or two wrong in a word); a different number,
symbol, word or shape is wrong, with a note why. Where a prompt exists to catch a confusion,
its `traps` are graded wrong by name. An answer that is not an answer at all (a letter that
is not one of the options) raises AskAgain: the screen asks again and nothing is graded.

A grader never raises on what a learner can type (empty, 10,000 characters, control
characters, emoji, right-to-left text): input is cleaned and capped before it is compared.
Everything a grader needs beyond the prompt (a computed value, the shown order of items or
options, the major-system decoder) is passed in, so the graders stay pure and fast.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

# Re-exported: the kinds, the screens and the tests reach every grader as graders.X.
from palace.review.answers import MAX_ANSWER_CHARS, clean, format_value  # noqa: F401
from palace.review.choice_grade import grade_choice, option_letter  # noqa: F401
from palace.review.cloze_grade import grade_cloze  # noqa: F401
from palace.review.order_grade import grade_order  # noqa: F401
from palace.review.peg_grade import grade_peg  # noqa: F401
from palace.review.text_grade import grade_predict, grade_recall  # noqa: F401
from palace.review.verdicts import SUGGESTED_RATING, TRAP_NOTE, AskAgain, Grade  # noqa: F401

# ---------------------------------------------------------------- dispatch


def grade(
    prompt: Any,
    given: str,
    *,
    expected_value: Any = None,
    shown_order: Sequence[int] | None = None,
    option_order: Sequence[int] | None = None,
    palace_word: str | None = None,
    word_to_number: Callable[[str], str] | None = None,
    **context: Any,
) -> Grade:
    """Grade `given` for `prompt` (any object with the Prompt fields of docs/CONTENT.md) by
    its kind's grader (palace/review/kinds/), with what `prepare` left in the view's
    grade_context (a kind of its own may add keys); ValueError for an unknown kind.

    Raises AskAgain when `given` is not an answer to this prompt (the screen asks again)."""
    from palace.review import kinds

    context.update(expected_value=expected_value, shown_order=shown_order,
                   option_order=option_order, palace_word=palace_word,
                   word_to_number=word_to_number)
    return kinds.of(prompt).grade(prompt, given, context)
