"""choice: pick the right option by its shown letter or its text (shuffled at every showing)."""

from __future__ import annotations

import random
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from palace.review.kinds import At, PromptKind

if TYPE_CHECKING:
    from palace.review.graders import Grade

LETTERS = "abcdefghijklmnopqrstuvwxyz"


class Choice(PromptKind):
    name = "choice"
    label = "multiple choice"
    placeholder = "the letter (a, b, …) or the option's text"
    fields = {"options": list, "answer": str}  # answer: the letter of the right option
    text_fields = frozenset({"options"})
    takes_accept = True  # 'c: linear time': a phrase that names option c (docs/CONTENT.md)

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        options, answer = prompt.get("options"), prompt.get("answer")
        if not isinstance(options, list) or not isinstance(answer, str):
            return
        if len(options) < 2:
            checker.add(shown, at("options"), f"{where}: a choice needs at least 2 options")
        letters = LETTERS[: len(options)]
        keys = prompt.get("accept")
        for entry in keys if isinstance(keys, list) else []:  # not a list: the loader says so
            m = re.match(r"^\s*([a-z])\s*:\s*\S", entry) if isinstance(entry, str) else None
            if m is None or m.group(1) not in letters:
                checker.add(shown, at("accept"), f"{where}: accept {entry!r} is not 'letter: "
                            f"phrase' for an option (a..{letters[-1] if letters else 'a'})")
        if len(answer.strip()) != 1 or answer.strip().lower() not in letters:
            checker.add(shown, at("answer"), f"{where}: answer {answer!r} is not the letter of an "
                        f"option (a..{letters[-1] if letters else 'a'})")

    def prepare(self, prompt: Any, view: Any) -> None:
        from palace.review import graders

        view.lines = [f"{graders.option_letter(i)}) {o}" for i, o in enumerate(prompt.options)]

    def on_show(self, view: Any, rng: random.Random | None = None) -> None:
        """The options in a fresh order every time (the right one's place is nothing to
        remember); the letter typed maps to this order."""
        from palace.review import graders

        prompt = view.prompt
        order = list(range(len(prompt.options)))
        (rng or random.Random()).shuffle(order)
        view.grade_context["option_order"] = order
        view.lines = [f"{graders.option_letter(k)}) {prompt.options[i]}"
                      for k, i in enumerate(order)]

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.review import graders

        return graders.grade_choice(list(prompt.options or []), prompt.answer or "", given,
                                    context.get("option_order"),
                                    tuple(getattr(prompt, "accept", ()) or ()))

    def anki_answer(self, prompt: Any, view: Any) -> str:
        from palace.review import graders

        return graders.grade_choice(list(prompt.options), prompt.answer, "").expected


KIND = Choice()
