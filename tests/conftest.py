"""Shared test setup: every test gets its own empty PALACE_HOME, so no test touches real data."""

from __future__ import annotations

import sys

import pytest


def pytest_configure(config):
    """Keep compiled modules between runs even where PYTHONDONTWRITEBYTECODE is set.

    That variable (this machine's shell sets it) stops Python writing `__pycache__` and stops
    pytest keeping its assertion-rewritten test modules, so every run compiled the palace, the
    engine and every test file again: 23 of the fast loop's 92 CPU-s under load. `__pycache__`
    is git-ignored; a read-only tree is fine too (a cache that cannot be written is skipped).
    """
    sys.dont_write_bytecode = False


def pytest_collection_modifyitems(items):
    """The browser tests (Chromium) are slow tests too: `-m "not slow"` leaves them out."""
    for item in items:
        if item.get_closest_marker("browser") is not None:
            item.add_marker(pytest.mark.slow)


@pytest.fixture(autouse=True)
def palace_home(tmp_path_factory, monkeypatch):
    home = tmp_path_factory.mktemp("palace_home")
    monkeypatch.setenv("PALACE_HOME", str(home))
    from palace import paths

    paths.set_data_dir(None)
    yield home
    paths.set_data_dir(None)


@pytest.fixture
def one_torch_thread():
    """torch on one intra-op thread for the test (small networks: faster and repeatable)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
