"""cloze: the hidden piece of a card's live source code (whitespace and quotes never count)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import cache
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
        from palace.review import code_signatures

        code_signatures.warm()  # in the worker: the first grade then imports nothing heavy
        context = grade_context(prompt)
        view.grade_context.update(context)  # the source shown is the source graded
        view.lines = context["source"].replace(prompt.fragment, BLANK, 1).splitlines()

    def focus_line(self, view: Any) -> int:
        return next((i for i, line in enumerate(view.lines) if BLANK in line), 0)

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.review import graders

        fragment = prompt.fragment or ""
        if context.get("source") is None:
            try:
                context = grade_context(prompt)
            except Exception:  # noqa: BLE001 - a source that cannot be read: the fragment alone
                context = {"source": "", "class_source": ""}
        source = context["source"]
        around, aliases = _around_and_aliases(source, context.get("class_source", ""), fragment)
        package = str(prompt.code or "").split(":")[0].split(".")[0]
        if package and "." in fragment:  # experience[2] for experience.reward (code_package.py)
            from palace.review.code_package import field_aliases

            aliases = (*aliases, *field_aliases(source, package))
        arities: tuple[tuple[str, int], ...] = ()
        if "*" in fragment and package:  # f(*batch): how many the package's f takes
            from palace.review.code_package import package_arities

            arities = package_arities(package)
        ints: frozenset[str] = frozenset()
        if "[" in fragment:  # x[int(n)] for x[n] where n is an int (code_index.py)
            from palace.review.code_index import int_names

            ints = int_names(source, package)
        return graders.grade_cloze(fragment, given, traps=tuple(getattr(prompt, "traps", ()) or ()),
                                   accept=tuple(getattr(prompt, "accept", ()) or ()),
                                   around=around, aliases=aliases, source=source,
                                   rank=getattr(prompt, "rank", None) or None, arities=arities,
                                   ints=ints)

    def anki_answer(self, prompt: Any, view: Any) -> str:
        return prompt.fragment

    def code_focus(self, prompt: Any, ref: str) -> list[str]:
        return [prompt.fragment] if prompt.code == ref and prompt.fragment else []


def grade_context(prompt: Any) -> dict[str, str]:
    """The live source of the prompt's code, and of the class that holds it (where its
    `self.relu1 = nn.ReLU()` is), read once per showing: `prepare` keeps them for `grade`."""
    import inspect

    from palace.live_code import live_source, resolve_ref

    source = live_source(prompt.code)
    class_source = ""
    module, _, qualname = str(prompt.code).partition(":")
    if "." in qualname:
        owner = f"{module}:{qualname.rsplit('.', 1)[0]}"
        try:
            if inspect.isclass(resolve_ref(owner)):
                class_source = live_source(owner)
        except Exception:  # noqa: BLE001 - no owner class: the function's own source only
            class_source = ""
    return {"source": source, "class_source": class_source}


@cache
def _around_and_aliases(source: str, class_source: str, fragment: str) -> tuple[tuple, tuple]:
    """What the grader reads from the source around the blank, by the source's own text (a
    changed source is a new key): the code around it, and the names it may be typed by."""
    from palace.review.cloze_grade import code_around
    from palace.review.code_context import module_functions, self_attributes, source_aliases

    # torch.relu(…) typed where the fragment calls its one ReLU module, self.relu1(…): that
    # module (a fragment with two of them, or another module, is not read this way)
    used = [(attribute, function) for attribute, function in module_functions(class_source)
            if re.search(rf"(?<![\w.]){re.escape(attribute)}(?!\w)", fragment)]
    functions = [function for _, function in used]
    aliases = (*source_aliases(source, fragment, class_source), *self_attributes(source),
               *((function, attribute) for attribute, function in used
                 if functions.count(function) == 1))
    return code_around(source, fragment), aliases


KIND = Cloze()
