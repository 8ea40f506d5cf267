"""Fixtures of the command-line tests."""

import pytest

from tests.helpers import GOOD


@pytest.fixture
def base(tmp_path):
    """A small valid scenario file (Cybership II, PID, 2 s at 100 Hz)."""
    p = tmp_path / "base.toml"
    p.write_text(GOOD)
    return p
