from __future__ import annotations

import numpy as np
import pytest


def scenario(model: str = "zhou2024_rov", **sections) -> dict:
    """A small scenario dict; keyword sections replace the defaults."""
    d = {
        "name": f"test-{model}",
        "vehicle": {"model": model},
        "timing": {"duration": 1.0, "plant_rate_hz": 1000, "control_rate_hz": 100},
        "controller": {"kind": "none"},
    }
    d.update(sections)
    return d


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
