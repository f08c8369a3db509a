"""Every code path a card names still exists in the live code.

A card that talks about `dqn.agent:AgentDQN._load_input` (in its code list or in its text) or
about `ReplayBuffer._gather` teaches the learner a name they will look for in the source; when
the code moves on, the card must move with it.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import dqn
from palace.content import load_palace
from palace.errors import PalaceError
from palace.live_code import resolve_ref

# "dqn.replay:ReplayBuffer._gather" (module:qualname), written anywhere in a text.
REF = re.compile(r"\b(dqn(?:\.\w+)+:[A-Za-z_]\w*(?:\.\w+)*)")
# "ReplayBuffer._gather", "AgentDQN.fill": a dqn class and one of its attributes.
DOTTED = re.compile(r"\b([A-Z][A-Za-z0-9]+)\.([A-Za-z_]\w*)\b")

CARD_FIELDS = ("story", "meaning", "why", "formula", "paper_check")
PROMPT_FIELDS = ("question", "explain")


def _dqn_classes() -> dict[str, type]:
    classes: dict[str, type] = {}
    for info in pkgutil.iter_modules(dqn.__path__, "dqn."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if inspect.isclass(obj) and obj.__module__ == info.name:
                classes[name] = obj
    return classes


def _texts():
    """(where, text) for every text a learner reads on a card or in its prompts."""
    for card in load_palace().cards():
        for name in CARD_FIELDS:
            yield f"{card.id} {name}", getattr(card, name)
        for prompt in card.prompts:
            for name in PROMPT_FIELDS:
                yield f"{prompt.id} {name}", getattr(prompt, name)


def test_code_lists_and_demos_resolve():
    missing = []
    for card in load_palace().cards():
        refs = card.code + ((card.demo,) if card.demo else ())
        refs += tuple(p.code for p in card.prompts if p.code)
        refs += tuple(p.compute for p in card.prompts if p.compute)
        for ref in refs:
            try:
                resolve_ref(ref)
            except PalaceError as exc:
                missing.append(f"{card.id}: {exc}")
    assert not missing, "\n".join(missing)


def test_module_paths_written_in_card_text_resolve():
    missing = []
    for where, text in _texts():
        for ref in REF.findall(text):
            try:
                resolve_ref(ref.rstrip("."))
            except PalaceError as exc:
                missing.append(f"{where}: {exc}")
    assert not missing, "\n".join(missing)


def test_class_attributes_named_in_card_text_exist():
    classes = _dqn_classes()
    assert {"AgentDQN", "ReplayBuffer", "FrameReplayBuffer", "Network"} <= classes.keys()
    named, missing = 0, []
    for where, text in _texts():
        for cls_name, attr in DOTTED.findall(text):
            cls = classes.get(cls_name)
            if cls is None:
                continue
            named += 1
            if not hasattr(cls, attr) and attr not in _instance_attributes(cls):
                missing.append(f"{where}: {cls_name}.{attr} no longer exists in {cls.__module__}")
    assert named >= 5  # the cards do name the code: a regex that finds nothing proves nothing
    assert not missing, "\n".join(missing)


def _instance_attributes(cls: type) -> set[str]:
    """Names assigned as `self.NAME` anywhere in the class's source (set in __init__ and such)."""
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return set()
    return set(re.findall(r"self\.([A-Za-z_]\w*)\s*(?::[^=\n]*)?=", source))


@pytest.mark.parametrize("text, ok", [
    ("see `dqn.agent:AgentDQN._load_input`", True),
    ("see dqn.agent:AgentDQN._no_such_method", False),
    ("see dqn.no_such_module:thing", False),
])
def test_the_reference_pattern_catches_a_dangling_path(text, ok):
    refs = REF.findall(text)
    assert len(refs) == 1
    try:
        resolve_ref(refs[0])
        resolved = True
    except PalaceError:
        resolved = False
    assert resolved is ok
