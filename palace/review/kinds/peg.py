"""peg: a number's major-system peg word, or the number of a peg (content/major.toml)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from palace.review.kinds import At, PromptKind

if TYPE_CHECKING:
    from palace.review.graders import Grade

DIRECTIONS = ("to_word", "to_number")


class Peg(PromptKind):
    name = "peg"
    label = "major-system peg"
    placeholder = "a peg word, or the number"
    fields = {"number": str, "direction": str}  # "84"; "to_word" or "to_number"

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        number, direction = prompt.get("number"), prompt.get("direction")
        if isinstance(number, str) and number not in checker.pegs():
            checker.add(shown, at("number"), f"{where}: number {number!r} has no peg in major.toml")
        if direction not in DIRECTIONS:
            checker.add(shown, at("direction"), f"{where}: direction {direction!r} must be "
                        "'to_word' or 'to_number'")

    def prepare(self, prompt: Any, view: Any) -> None:
        from palace.major import PEG_IN_TEXT, load_major, word_to_number

        view.grade_context["palace_word"] = load_major().peg(prompt.number)
        view.grade_context["word_to_number"] = word_to_number
        # The story's own peg words for this number ("two MOONS (32)"): right, plural and all.
        view.grade_context["story_words"] = frozenset(
            word.casefold() for word, number in PEG_IN_TEXT.findall(view.story)
            if number == prompt.number)

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.review import graders

        palace_word, word_to_number = context.get("palace_word"), context.get("word_to_number")
        if word_to_number is None or palace_word is None:
            raise ValueError("a peg prompt needs palace_word and word_to_number")
        return graders.grade_peg(str(prompt.number), prompt.direction or "to_word", palace_word,
                                 given, word_to_number, context.get("story_words", frozenset()))

    def anki_answer(self, prompt: Any, view: Any) -> str:
        word = view.grade_context.get("palace_word", "")
        return prompt.number if prompt.direction == "to_number" else word


KIND = Peg()
