"""Prompt kinds: one object per kind, the one place that says what a kind is.

A kind names the fields its prompts need in the TOML (docs/CONTENT.md), checks them for
`palace check`, prepares what the review screen shows under the question, grades an answer,
says what the back of its Anki note shows, and gives the words the card and the answer box
use for it. The loader (palace/content.py), `palace check`, the graders' `grade`, the review
session and screen, the card screen and the Anki export all ask this registry; none of them
lists the kinds.

The six kinds of the palace are the modules of this package. A new kind is one module more:
a `PromptKind` subclass, `register(MyKind())`, and an import below (or, in a test, a
`register` at test time and `unregister` after: tests/test_prompt_kinds.py). The kinds import
their graders (palace/review/graders.py) inside the methods, so loading content stays light.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:
    import random

    from palace.review.graders import Grade

# A table's lines in the TOML as `palace check` sees them: at(key) is the line of a key.
At = Callable[[str | None], int]


class PromptKind:
    """What one kind of prompt is. Subclasses set the class attributes and override what
    differs; every method gets the loaded `Prompt` (or, in `check`, the raw TOML table)."""

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""  # on the card, after the question: "(multiple choice)"
    placeholder: ClassVar[str] = "type your answer, Enter to check"  # the review answer box
    # Fields a prompt of this kind must have, beyond id/kind/question: str, or list (of strings).
    fields: ClassVar[Mapping[str, type]] = {}
    # Those of `fields` that are text a learner reads: placeholders ({seed.gamma}) are filled.
    text_fields: ClassVar[frozenset[str]] = frozenset()
    # The optional grading fields it takes (docs/CONTENT.md): traps, tolerance, accept, rank.
    takes_traps: ClassVar[bool] = False
    takes_tolerance: ClassVar[bool] = False
    takes_accept: ClassVar[bool] = False
    takes_rank: ClassVar[bool] = False  # `rank`: the tensors' rank its code's dims count
    # The lines under the question are code (highlighted; folded to `focus_line` once graded).
    shows_code: ClassVar[bool] = False

    # -- palace check ---------------------------------------------------------------------

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        """Report this kind's content problems with `checker.add(shown, at(key), message)`.
        The fields' presence and types are checked already (by the loader)."""

    def right_answers(self, prompt: dict[str, Any]) -> list[str]:
        """The answers written in the TOML table that are right (a trap may not be one)."""
        return []

    # -- review ---------------------------------------------------------------------------

    def prepare(self, prompt: Any, view: Any) -> None:
        """Fill `view.lines` (shown under the question) and `view.grade_context` (what `grade`
        needs). Runs in a worker: it may import project code; an exception skips the prompt."""

    def on_show(self, view: Any, rng: random.Random | None = None) -> None:
        """Called each time the prepared prompt is shown (a choice shuffles its options)."""

    def focus_line(self, view: Any) -> int:
        """The line of `view.lines` the screen scrolls to (a cloze's blank)."""
        return 0

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        raise NotImplementedError(f"kind {self.name!r} has no grader")

    # -- elsewhere ------------------------------------------------------------------------

    def anki_answer(self, prompt: Any, view: Any) -> str:
        """The back of the prompt's Anki note (after `prepare`)."""
        return ""

    def code_focus(self, prompt: Any, ref: str) -> list[str]:
        """Pieces of the live source of `ref` this prompt is about (the card unfolds them)."""
        return []


_KINDS: dict[str, PromptKind] = {}


def register(kind: PromptKind) -> PromptKind:
    """Add a kind (ValueError if its name is taken or it says nothing about its fields)."""
    if not kind.name or not kind.name.isidentifier():
        raise ValueError(f"a prompt kind needs a name that is an identifier, not {kind.name!r}")
    if kind.name in _KINDS:
        raise ValueError(f"prompt kind {kind.name!r} is registered already")
    if not kind.text_fields <= set(kind.fields):
        raise ValueError(f"prompt kind {kind.name!r}: text_fields must be among its fields")
    _KINDS[kind.name] = kind
    return kind


def unregister(name: str) -> None:
    """Remove a kind (a test's fixture kind, after the test)."""
    _KINDS.pop(name, None)


def get(name: str) -> PromptKind:
    """The kind called `name`; KeyError if there is none."""
    return _KINDS[name]


def of(prompt: Any) -> PromptKind:
    """The kind of a prompt (ValueError naming the prompt for an unknown kind)."""
    try:
        return _KINDS[prompt.kind]
    except KeyError:
        raise ValueError(f"prompt {getattr(prompt, 'id', '?')}: unknown kind "
                         f"{prompt.kind!r}") from None


def names() -> tuple[str, ...]:
    """Every kind's name, in the order they were registered (the palace's six first)."""
    return tuple(_KINDS)


def all_kinds() -> tuple[PromptKind, ...]:
    return tuple(_KINDS.values())


def joined(names_: list[str], last: str = "and") -> str:
    """'recall, cloze and predict' (for messages that list kinds)."""
    return names_[0] if len(names_) == 1 else f"{', '.join(names_[:-1])} {last} {names_[-1]}"


# The palace's kinds, in the order messages list them (`palace check`, `--flip`).
from palace.review.kinds import choice, cloze, order, peg, predict, recall  # noqa: E402

for _module in (recall, choice, order, cloze, predict, peg):
    register(_module.KIND)
