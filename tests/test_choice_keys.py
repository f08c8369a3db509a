"""A choice prompt's `accept` keys ('c: linear time'): a phrase that names one option where the
learner's words share none with its text (docs/CONTENT.md)."""

from __future__ import annotations

import pytest

from palace.review import graders
from palace.review.choice_grade import option_by_key
from palace.review.kinds.choice import KIND

OPTIONS = ["It has no maximum length", "It is a linked list of blocks: the middle costs O(n)",
           "It is not thread-safe"]
KEYS = ["b: linear time", "a: unbounded", "c: race condition"]


def test_a_key_phrase_names_its_option_and_grades_it():
    assert option_by_key("random access into a deque is linear time", KEYS, 3) == 1
    assert graders.grade_choice(OPTIONS, "b", "indexing is linear time", accept=KEYS).right
    wrong = graders.grade_choice(OPTIONS, "b", "a race condition between threads", accept=KEYS)
    assert wrong.verdict == "wrong" and "you chose c)" in wrong.detail


def test_a_negated_key_or_two_options_keys_name_nothing():
    assert option_by_key("it is not linear time", KEYS, 3) is None
    assert option_by_key("linear time, or a race condition", KEYS, 3) is None
    assert option_by_key("a reply: no, linear time", KEYS, 3) is None  # 'no' not at the start
    assert option_by_key("no, linear time", KEYS, 3) == 1  # a yes/no reply is no negation


def test_a_key_for_no_option_or_of_another_form_is_ignored_by_the_grader():
    assert option_by_key("linear time", ["e: linear time", "linear time", 7], 3) is None


class _Checker:
    def __init__(self) -> None:
        self.messages: list[str] = []

    def add(self, shown: str, line: int, message: str) -> None:
        self.messages.append(message)


@pytest.mark.parametrize("entry", ["linear time", "e: linear time", "b:", 3])
def test_palace_check_reports_a_key_that_is_not_letter_colon_phrase(entry):
    checker = _Checker()
    prompt = {"options": OPTIONS, "answer": "b", "accept": ["b: linear time", entry]}
    KIND.check(checker, "prompt p", {}, prompt, lambda key: 1, "room.toml")
    assert len(checker.messages) == 1 and "is not 'letter: phrase'" in checker.messages[0]


def test_palace_check_takes_good_keys():
    checker = _Checker()
    KIND.check(checker, "prompt p", {}, {"options": OPTIONS, "answer": "b", "accept": KEYS},
               lambda key: 1, "room.toml")
    assert checker.messages == []
