"""recall: type the answer; text normalised, numbers read as numbers (docs/CONTENT.md)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from palace.review.kinds import At, PromptKind

if TYPE_CHECKING:
    from palace.review.graders import Grade


class Recall(PromptKind):
    name = "recall"
    label = "recall"
    placeholder = "type your answer, Enter to check"
    fields = {"answers": list}  # the first is the one shown after grading
    text_fields = frozenset({"answers"})
    takes_traps = True
    takes_tolerance = True

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        answers = prompt.get("answers")
        if isinstance(answers, list) and not [a for a in answers if isinstance(a, str) and a.strip()]:
            checker.add(shown, at("answers"), f"{where}: answers is empty")

    def right_answers(self, prompt: dict[str, Any]) -> list[str]:
        answers = prompt.get("answers")
        return [a for a in answers if isinstance(a, str)] if isinstance(answers, list) else []

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.review import graders

        return graders.grade_recall(list(prompt.answers or []), given,
                                    traps=tuple(getattr(prompt, "traps", ()) or ()),
                                    tolerance=float(getattr(prompt, "tolerance", 0.0) or 0.0),
                                    question=str(getattr(prompt, "question", "") or ""))

    def anki_answer(self, prompt: Any, view: Any) -> str:
        return prompt.answers[0] if prompt.answers else ""


KIND = Recall()
