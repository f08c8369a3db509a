"""order: put the items (shown in a fixed shuffle) in the right order; partial credit."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from palace.review.kinds import At, PromptKind

if TYPE_CHECKING:
    from palace.review.graders import Grade


class Order(PromptKind):
    name = "order"
    label = "put in order"
    placeholder = "the numbers in the right order, e.g. 3 1 2 (or the names)"
    fields = {"items": list}  # in the right order
    text_fields = frozenset({"items"})

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        items = prompt.get("items")
        if isinstance(items, list):
            if len(items) < 3:
                checker.add(shown, at("items"), f"{where}: an order prompt needs at least 3 items")
            if len(set(items)) != len(items):
                checker.add(shown, at("items"), f"{where}: items repeat, so their order is ambiguous")

    def prepare(self, prompt: Any, view: Any) -> None:
        from palace.review.session import shuffled_order

        order = shuffled_order(prompt.id, len(prompt.items))
        view.lines = [f"{k + 1}. {prompt.items[i]}" for k, i in enumerate(order)]
        view.grade_context["shown_order"] = order

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.review import graders

        return graders.grade_order(list(prompt.items or []), given, context.get("shown_order"))

    def anki_answer(self, prompt: Any, view: Any) -> str:
        return " → ".join(prompt.items)


KIND = Order()
