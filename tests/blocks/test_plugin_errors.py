"""A plugin with a mistake is bad input: exit 2 and at most three lines that name the plugin's file and the
line of the mistake, whether numba cannot type it, it reads a name that does not exist, or Python cannot
parse it. numba's whole text goes to a log file whose path the message gives."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from marinesmc.cli import main

pytestmark = pytest.mark.slow  # each compiles (and fails to type) a plugin

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: (case, the line as the example has it, the line with the mistake, words the message must hold)
MISTAKES = [
    ("array-for-number", "w1[i] = -(cp[i] * e + cp[n + i] * ed)", "w1[i] = -(cp * e + cp[n + i] * ed)",
     "`cp` is an array where a number is expected"),
    ("array-into-element", "internals[i] = -e", "internals[i] = -cs", "`cs` is an array where a number is expected"),
    ("undefined-name", "acc = VC[VC_G, i]", "acc = VCX[VC_G, i]", "`VCX` is not defined"),
    ("syntax", "n = eta.shape[0]", "n = eta.shape[0", "SyntaxError"),
    ("undefined-name-in-a-helper", "internals[i] = -e", "internals[i] = -_gain(e)", "`UNDEFINED_GAIN` is not defined"),
    ("an-argument-missing", "u, internals, w1, w2, w3, W):", "u, internals, w1, w2, w3):",
     "step takes 20 arguments; a controller step takes 21"),
]
#: a compiled helper of the plugin's own, for the case that calls it: its second line reads an undefined name
HELPER = "@njit(cache=True)\ndef _gain(x):\n    return x * UNDEFINED_GAIN\n\n\n"


def _planted(tmp_path: Path, case: str, good: str, bad: str) -> tuple[Path, Path, int]:
    """A copy of examples/my_pd.py with one mistake, under a kind of its own, and a scenario that uses it;
    returns (plugin, scenario, line of the mistake)."""
    kind = "my_pd_" + case.replace("-", "_")
    src = (EXAMPLES / "my_pd.py").read_text().replace('"my_pd"', f'"{kind}"')
    assert src.count(good) == 1
    src = src.replace(good, bad)
    if "_gain(" in bad:
        src = src.replace("@njit(cache=True)\ndef step(", HELPER + "@njit(cache=True)\ndef step(")
    plugin = tmp_path / f"{kind}.py"
    plugin.write_text(src)
    mark = "UNDEFINED_GAIN" if "_gain(" in bad else bad
    line = next(i for i, text in enumerate(src.splitlines(), 1) if mark in text)
    toml = (EXAMPLES / "my_pd-rov6.toml").read_text().replace('"my_pd.py"', f'"{plugin.name}"')
    toml = re.sub(r'kind = "my_pd"', f'kind = "{kind}"', toml)
    scenario = tmp_path / f"{kind}.toml"
    scenario.write_text(toml)
    return plugin, scenario, line


@pytest.mark.parametrize(("case", "good", "bad", "words"), MISTAKES, ids=[m[0] for m in MISTAKES])
def test_a_mistake_in_a_plugin_is_exit_2_naming_its_file_and_line(tmp_path, capsys, case, good, bad, words):
    plugin, scenario, line = _planted(tmp_path, case, good, bad)
    code = main(["run", str(scenario), "--set", "timing.duration=0.05", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    lines = err.splitlines()
    assert 1 <= len(lines) <= 3, err
    assert f"{plugin.resolve()}:{line}:" in lines[0], err
    assert words in err
    assert "Traceback" not in err
    log = re.search(r"numba's full message: (\S+\.log)", err)
    if case not in ("syntax", "an-argument-missing"):  # a typing error keeps numba's whole text (the others
        # are caught before numba sees the plugin)
        assert log is not None and "Failed in nopython mode" in Path(log.group(1)).read_text()
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_the_unmodified_example_still_runs(tmp_path, capsys):
    plugin, scenario, _ = _planted(tmp_path, "unmodified", "n = eta.shape[0]", "n = eta.shape[0]")
    assert main(["run", str(scenario), "--set", "timing.duration=0.05", "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "metrics.json").is_file()


def test_an_error_of_the_packages_own_blocks_is_not_blamed_on_a_plugin():
    """Where numba's text names no line of a user's file and no name a user's function reads, the error is
    the package's own: it is raised as it is (block_compile_error gives None)."""
    from marinesmc import blocks
    from marinesmc.sim.diagnose import block_compile_error

    pid, none = blocks.controller("pid"), blocks.observer("none")
    text = ("Failed in nopython mode pipeline (step: nopython frontend)\nNameError: name 'np' is not defined\n"
            "During: resolving callee type: type(CPUDispatcher(<function step at 0x7f00>))\n"
            f"During: typing of call at {pid.module.replace('.', '/')}.py (40)\n")
    assert block_compile_error(RuntimeError(text), [pid.step, none.output, none.update]) is None
