"""Shared test helpers: a small scenario as plain data, and a good scenario file's text."""

from __future__ import annotations

import textwrap

GOOD = textwrap.dedent("""
    name = "cli-test"
    [vehicle]
    model = "cybership2"
    [timing]
    duration = 2.0
    plant_rate_hz = 100
    control_rate_hz = 100
    [reference]
    kind = "constant"
    value = { x = 1.0 }
    [controller]
    kind = "pid"
    kp = { x = 40 }
    kd = { x = 60 }
""")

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
