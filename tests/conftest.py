"""Shared test setup: every test gets its own empty PALACE_HOME, so no test touches real data."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def palace_home(tmp_path_factory, monkeypatch):
    home = tmp_path_factory.mktemp("palace_home")
    monkeypatch.setenv("PALACE_HOME", str(home))
    from palace import paths

    paths.set_data_dir(None)
    yield home
    paths.set_data_dir(None)
