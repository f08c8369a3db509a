"""predict: the value a function of the project computes (run when the prompt is prepared)."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from palace.review.kinds import At, PromptKind

if TYPE_CHECKING:
    from palace.review.graders import Grade


class Predict(PromptKind):
    name = "predict"
    label = "predict what the code computes"
    placeholder = "the value or shape, e.g. 0.5 or (6, 3)"
    fields = {"compute": str}  # "palace.predictions.<room_module>:function", no arguments
    takes_traps = True
    takes_tolerance = True

    def check(self, checker: Any, where: str, card: dict[str, Any], prompt: dict[str, Any],
              at: At, shown: str) -> None:
        """The function is the module's own, runs, and returns a value (timed: a slow one
        is listed, since it runs when the prompt is shown)."""
        from palace.check import SLOW_PREDICT_S, foreign_function
        from palace.content import Prompt, ref_problem
        from palace.errors import PalaceError
        from palace.live_code import compute_prediction

        ref = prompt.get("compute")
        if not isinstance(ref, str) or ref_problem(ref) is not None:
            return  # the loader reported it; nothing outside the project's packages is run
        probe = Prompt(id=str(prompt.get("id")), card_id="", room_id="", kind=self.name,
                       question="", compute=ref)
        checker.import_engines()
        started = time.perf_counter()
        try:
            problem = foreign_function(ref)
            if problem is not None:
                checker.add(shown, at("compute"), f"{where}: {problem}")
                return
            value = compute_prediction(probe)
        except PalaceError as exc:  # it does not resolve: the message names prompt and ref
            checker.add(shown, at("compute"), str(exc))
            return
        except Exception as exc:
            checker.add(shown, at("compute"),
                        f"{where}: compute {ref} failed: {type(exc).__name__}: {exc}")
            return
        seconds = time.perf_counter() - started
        if seconds > SLOW_PREDICT_S:
            checker.slow.append((ref, seconds))
        if value is None:
            checker.add(shown, at("compute"), f"{where}: compute {ref} returned no value")

    def prepare(self, prompt: Any, view: Any) -> None:
        from palace.live_code import compute_prediction

        view.grade_context["expected_value"] = compute_prediction(prompt)

    def grade(self, prompt: Any, given: str, context: Mapping[str, Any]) -> Grade:
        from palace.review import graders

        return graders.grade_predict(context.get("expected_value"), given,
                                     traps=tuple(getattr(prompt, "traps", ()) or ()),
                                     tolerance=float(getattr(prompt, "tolerance", 0.0) or 0.0),
                                     question=str(getattr(prompt, "question", "") or ""))

    def anki_answer(self, prompt: Any, view: Any) -> str:
        from palace.review import graders

        return graders.format_value(view.grade_context["expected_value"])


KIND = Predict()
