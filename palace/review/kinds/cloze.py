"""cloze: the hidden piece of a card's live source code (whitespace and quotes never count)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from palace.review.kinds import At, PromptKind

if TYPE_CHECKING:
    from palace.review.graders import Grade

BLANK = "▁▁▁▁"  # what stands in the code for the hidden fragment


def _normalise(text: str) -> str:
    return " ".join(text.split())


class Cloze(PromptKind):
    name = "cloze"
    label = "fill the gap in the code"
    placeholder = "the hidden piece of code"
    fields = {"code": str, "fragment": str}  # one of the card's code refs; text of its source
    takes_traps = True
    takes_accept = True
    takes_rank = True
    shows_code = True

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        ref, fragment = prompt.get("code"), prompt.get("fragment")
        if not isinstance(ref, str) or not isinstance(fragment, str):
            return
        card_code = card.get("code") if isinstance(card.get("code"), list) else []
        if ref not in card_code:
            checker.add(shown, at("code"), f"{where}: code {ref!r} is not one of the card's code refs")
        if not fragment.strip():
            checker.add(shown, at("fragment"), f"{where}: fragment is empty")
            return
        source = checker.source(ref, shown, at("code"))
        if source is not None and _normalise(fragment) not in _normalise(source):
            checker.add(shown, at("fragment"), f"{where}: cloze fragment {_normalise(fragment)!r} "
                        f"is no longer in the live source of {ref}")

    def right_answers(self, prompt: dict[str, Any]) -> list[str]:
        fragment = prompt.get("fragment")
        return [fragment] if isinstance(fragment, str) else []

    def prepare(self, prompt: Any, view: Any) -> None:
        from palace.live_code import live_source

        source = live_source(prompt.code)
        view.lines = source.replace(prompt.fragment, BLANK, 1).splitlines()

    def focus_line(self, view: Any) -> int:
        return next((i for i, line in enumerate(view.lines) if BLANK in line), 0)

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.live_code import live_source
        from palace.review import graders
        from palace.review.cloze_grade import code_around
        from palace.review.code_context import source_aliases

        fragment = prompt.fragment or ""
        try:
            source = live_source(prompt.code)
            around, aliases = code_around(source, fragment), source_aliases(source, fragment)
        except Exception:  # noqa: BLE001 - a source that cannot be read: the fragment alone
            source, around, aliases = "", (), ()
        return graders.grade_cloze(fragment, given, traps=tuple(getattr(prompt, "traps", ()) or ()),
                                   accept=tuple(getattr(prompt, "accept", ()) or ()),
                                   around=around, aliases=aliases, source=source,
                                   rank=getattr(prompt, "rank", None) or None)

    def anki_answer(self, prompt: Any, view: Any) -> str:
        return prompt.fragment

    def code_focus(self, prompt: Any, ref: str) -> list[str]:
        return [prompt.fragment] if prompt.code == ref and prompt.fragment else []


KIND = Cloze()
