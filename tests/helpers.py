"""Shared test helpers: a small scenario as plain data, a good scenario file's text, and the check of a
command line's one-line error."""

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


def one_line_error(argv: list, capsys, field: str, code: int = 2) -> str:
    """Run the command line ``argv`` (items made strings); assert exit ``code``, one line on stderr naming
    ``field`` and no traceback; return that line."""
    from marinesmc.cli import main

    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == code, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert field in lines[0], lines[0]
    return lines[0]
