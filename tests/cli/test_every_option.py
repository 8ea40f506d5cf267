"""Every option (and argument) of every command refuses a bad value before anything runs: exit 2 and one line on
stderr naming it, no traceback, nothing written, within seconds (the MAVLink commands never wait for a vehicle).

The commands and their parameters are read from the command line's own definition (typer's command tree, as the
documentation's CLI reference does); each parameter that takes a value has a table of bad values for its kind
below, and a parameter added without one (or without a reason in SKIP) fails
:func:`test_every_parameter_is_covered`."""

from __future__ import annotations

import os
import re
import signal
import socket
import stat
from pathlib import Path
from typing import Any

import pytest
import typer.main

from marinesmc.cli import app, main
from tests.helpers import GOOD

pytestmark = pytest.mark.slow  # some 400 cases and one short run: about 40 s

#: a case running longer than this (s) is a hang
HANG_S = 20

# ------------------------------------------------------------------ bad values by kind
#: a positive finite quantity (a rate, a time, a memory budget)
POSITIVE = ["-1", "0", "nan", "inf", "-inf", "1e308", "abc", ""]
#: a fraction in [0, 1] (0 is valid)
FRACTION = ["-1", "2", "nan", "inf", "-inf", "1e308", "abc", ""]
#: a PWM pulse width in 1000..2000 us (--pwm-min below 1500, --pwm-max above)
PWM = [*POSITIVE, "1500", "2500"]
#: a whole number >= 1
COUNT = ["0", "-1", str(10**12), "abc", "", "1.5", "nan"]
#: a whole number >= 0 (0: the default)
COUNT0 = ["-1", str(10**12), "abc", "", "1.5"]
#: a MAVLink system id, 1..255
SYSTEM_ID = ["0", "-1", "256", str(10**12), "abc", "", "1.5"]
#: a file that is read: missing, a directory, nothing, a device
IN_FILE = ["@missing", "@dir", "", "/dev/null"]
#: a scenario (file or built-in id)
SCENARIO = [*IN_FILE, "no-such-id"]
#: a directory that is written: a device, the command's own input (a regular file), nothing, below a file
OUT_DIR = ["/dev/null", "@input", "", "@under-file"]
#: --set key=value
SET = ["abc", "", "=1", "nosuch.field=1", "timing.duration=nan", "timing.duration=-1"]
#: --start-time (with --export / --to csv, which it goes with)
START_TIME = ["abc", "", "nan", "inf", "-inf", "-1", "1e308", "2026-05-01T12:00:00", "2026-13-01T00:00:00Z"]
#: --scheduler
SCHEDULER = ["abc", "", "local:0", "local:-1", "local:abc", "local:100000", "tcp://", "tcp://:8786",
             "tcp://localhost:99999"]
#: --connect
CONNECT = ["abc", "", "udpin:0.0.0.0:0", "udpin:0.0.0.0:99999", "udpin::14550", "tcp:localhost", "udpin:h:1:2"]
#: --channels of the 6-thruster BlueROV2
CHANNELS = ["abc", "", "0", "17", "1,1,2,3,4,5", "1,2", "1,2,3,4,5,6,7", "1,2,3,4,5,x"]

CSV = {"--export": "csv"}  # what --start-time goes with

#: the bad values of each parameter (command, option or ARGUMENT): a value, or (value, other parameters)
TABLE: dict[tuple[str, str], list[Any]] = {
    ("describe", "KIND"): ["abc", ""],
    ("describe", "--plugin"): [*IN_FILE, "@scenario"],
    ("schema", "--plugin"): [*IN_FILE, "@scenario"],
    ("run", "FILE"): SCENARIO,
    ("run", "--set"): SET,
    ("run", "--out"): OUT_DIR,
    ("run", "--params"): [*IN_FILE, "@scenario"],
    ("run", "--max-memory"): POSITIVE,
    ("run", "--export"): ["abc", "", "CSV"],
    ("run", "--start-time"): [*((v, CSV) for v in START_TIME), "0"],  # "0" without --export
    ("reproduce", "IDS"): SCENARIO,
    ("reproduce", "--out"): OUT_DIR,
    ("reproduce", "--jobs"): COUNT0,
    ("reproduce", "--max-memory"): POSITIVE,
    ("reproduce", "--scheduler"): SCHEDULER,
    ("reproduce", "--export"): ["abc", "", "CSV", ("csv", {"--series": "--no-series"})],
    ("reproduce", "--start-time"): [*((v, CSV) for v in START_TIME), "0"],
    ("tune", "TARGET"): SCENARIO,
    ("tune", "--param"): ["abc", "", "controller.kp.x=nan:1", "controller.kp.x=5:1", "controller.kp.x=1:10:cube",
                          "controller.kp.x=0:10:log", "controller.kp.x=1:inf", "nosuch.field=1:2"],
    ("tune", "--objective"): ["", "abc(", "import os", "__import__('os')", "nosuch.x"],
    ("tune", "--trials"): COUNT,
    ("tune", "--seed"): COUNT0,
    ("tune", "--statistic"): ["abc", "", "p101", "p-1", "P95"],
    ("tune", "--set"): SET,
    ("tune", "--jobs"): COUNT0,
    ("tune", "--scheduler"): SCHEDULER,
    ("tune", "--storage"): ["abc", "", "nosuch://x", "sqlite:///@under-file/t.db"],
    ("tune", "--study-name"): [""],
    ("tune", "--out"): OUT_DIR,
    ("report", "DIR"): ["@missing", "", "/dev/null", "@scenario", "@dir"],
    ("export", "RESULT"): [*IN_FILE, "@scenario"],
    ("export", "--to"): ["abc", "", "CSV"],
    ("export", "--out"): ["/dev/null", "@input", "", "@under-file"],
    ("export", "--frame"): ["abc", "", "NED"],
    ("export", "--start-time"): START_TIME,
    ("plot", "RESULTS"): [*IN_FILE, "@scenario"],
    ("plot", "--signals"): ["", "nosuch.*"],
    ("plot", "--vs"): [*IN_FILE, "@scenario"],
    ("plot", "--out"): ["/dev/null", "@input", "", "@under-file", "o/p.xyz", "@dir"],
    ("bench", "--c-ref"): [*IN_FILE, "@scenario"],
    ("bench", "--repeats"): COUNT,
    ("mavlink-control", "SCENARIO"): SCENARIO,
    ("mavlink-control", "--connect"): CONNECT,
    ("mavlink-control", "--rate"): POSITIVE,
    ("mavlink-control", "--duration"): POSITIVE,
    ("mavlink-control", "--timeout"): POSITIVE,
    ("mavlink-control", "--pwm-min"): PWM,
    ("mavlink-control", "--pwm-max"): PWM,
    ("mavlink-control", "--channels"): CHANNELS,
    ("mavlink-control", "--reverse"): ["nosuch", ""],
    ("mavlink-control", "--mode"): ["abc", ""],
    ("mavlink-control", "--system"): SYSTEM_ID,
    ("mavlink-control", "--max-late"): FRACTION,
    ("mavlink-control", "--signing-key"): [*IN_FILE, "@scenario"],
    ("mavlink-control", "--set"): SET,
    ("mavlink-control", "--out"): OUT_DIR,
    ("benchmark", "CONTROLLERS"): [*IN_FILE, "abc", "pid.py", "x.toml"],
    ("benchmark", "--tasks"): ["abc", "", ",", "thruster-lost,,x", "@missing"],
    ("benchmark", "--draws"): ["1", *COUNT],
    ("benchmark", "--trials"): COUNT,
    ("benchmark", "--seeds"): COUNT,
    ("benchmark", "--tuning-draws"): COUNT,
    ("benchmark", "--jobs"): COUNT0,
    ("benchmark", "--scheduler"): SCHEDULER,
    ("benchmark", "--out"): ["/dev/null", "", "@under-file"],
    ("mavlink-sim", "SCENARIO"): SCENARIO,
    ("mavlink-sim", "--connect"): CONNECT,
    ("mavlink-sim", "--system"): SYSTEM_ID,
    ("mavlink-sim", "--channels"): CHANNELS,
    ("mavlink-sim", "--idle-timeout"): POSITIVE,
    ("mavlink-sim", "--gcs-system"): SYSTEM_ID,
    ("mavlink-sim", "--max-late"): FRACTION,
    ("mavlink-sim", "--signing-key"): [*IN_FILE, "@scenario"],
    ("mavlink-sim", "--set"): SET,
    ("mavlink-sim", "--out"): OUT_DIR,
}

#: parameters without a bad value, and why
SKIP = {
    ("schema", "--study"): "a flag",
    ("benchmark", "--quick"): "a flag",
    ("benchmark", "--builtin"): "a flag",
    ("benchmark", "--shipped"): "a flag (--shipped/--no-shipped)",
    ("reproduce", "--series"): "a flag (--series/--no-series); with --export see ('reproduce', '--export')",
    ("reproduce", "--resume"): "a flag",
    ("bench", "--check"): "a flag",
    ("bench", "--lenient"): "a flag; without --check: test_a_flag_that_needs_another_is_refused",
    ("bench", "--reproduce"): "a flag (--reproduce/--no-reproduce)",
    ("mavlink-control", "--skip-param-check"): "a flag",
    ("mavlink-control", "--lockstep"): "a flag",
    ("mavlink-sim", "--lockstep"): "a flag",
    ("mavlink-sim", "--odometry"): "a flag (--odometry/--no-odometry)",
}

#: the bad values that are in fact valid (the command runs and exits 0), and why
VALID: dict[tuple[str, str, str], str] = {
    ("run", "--max-memory", "1e308"): "a finite budget larger than any machine is no limit ($MARINESMC_MAX_MEMORY_GIB "
                                      "takes it too)",
    ("reproduce", "--max-memory", "1e308"): "as for run",
}

#: each command's valid arguments, which a case changes one of; the command would do its work (briefly) with them
BASE: dict[str, dict[str, Any]] = {
    "describe": {"KIND": "pid"},
    "schema": {},
    "run": {"FILE": "@scenario", "--out": "o"},
    "reproduce": {"IDS": "@scenario", "--jobs": "1", "--out": "o"},
    "tune": {"TARGET": "@scenario", "--param": "controller.kp.x=10:50", "--objective": "ss_rmse.x", "--trials": "1",
             "--jobs": "1", "--out": "o"},
    "report": {"DIR": "@env"},
    "export": {"RESULT": "@result", "--to": "csv", "--out": "o/r.csv"},
    "plot": {"RESULTS": "@result", "--out": "o/p.png"},
    "bench": {"--repeats": "1"},
    "benchmark": {"CONTROLLERS": "pid", "--tasks": "thruster-lost", "--draws": "2", "--trials": "1", "--seeds": "1",
                  "--tuning-draws": "1", "--jobs": "1", "--out": "o"},
    # a UDP port nothing sends to: a command that got past its checks would wait for the other end
    "mavlink-control": {"SCENARIO": "bluerov2-6t-pid-circle", "--connect": "udpin:127.0.0.1:@port",
                        "--set": "timing.duration=0.5", "--out": "o"},
    "mavlink-sim": {"SCENARIO": "bluerov2-6t-pid-circle", "--connect": "udpin:127.0.0.1:@port",
                    "--set": "timing.duration=0.5", "--out": "o"},
}

#: "@input" of each command (a file it reads, given as the output), with what makes it an input
INPUT: dict[str, tuple[str, dict[str, Any]]] = {
    "run": ("@scenario", {}), "reproduce": ("@scenario", {}), "tune": ("@scenario", {}),
    "export": ("@result", {}), "plot": ("@result", {}),
    "mavlink-control": ("@key", {"--signing-key": "@key"}), "mavlink-sim": ("@key", {"--signing-key": "@key"}),
}

#: what the one-line error of a bad ARGUMENT may call it besides its name: the scenario loader's "file" (it cannot
#: be read) or "scenario" (no such id), one ID or RESULT of several
ARG_FIELD = {("run", "FILE"): ("file", "scenario"), ("mavlink-control", "SCENARIO"): ("scenario", "file"),
             ("mavlink-sim", "SCENARIO"): ("scenario", "file"), ("reproduce", "IDS"): ("ID",),
             ("plot", "RESULTS"): ("RESULT",)}


# ------------------------------------------------------------------ the command tree
def _key(p: Any) -> str:
    return p.opts[0] if p.param_type_name == "option" else (p.metavar or p.name).upper()


def _tree() -> dict[str, Any]:
    group = typer.main.get_command(app)
    ctx = group.context_class(group, info_name="marinesmc")
    return {name: group.get_command(ctx, name) for name in group.list_commands(ctx)}


COMMANDS = _tree()
PARAMS = {(name, _key(p)): p for name, cmd in COMMANDS.items() for p in cmd.params if p.name != "help"}


def _cases() -> list[Any]:
    out = []
    for (cmd, key), values in TABLE.items():
        for v in values:
            value, extra = v if isinstance(v, tuple) else (v, {})
            if value == "@input":
                value, more = INPUT[cmd]
                extra = {**extra, **more}
            label = f"{cmd} {key}={value!r}" + "".join(f" {k}={w!r}" for k, w in extra.items())
            out.append(pytest.param(cmd, key, value, extra, id=label))
    return out


def test_every_parameter_is_covered():
    """A new option (or argument) needs bad values in TABLE or a reason in SKIP; none is in both."""
    assert set(TABLE) | set(SKIP) == set(PARAMS), (set(PARAMS) - set(TABLE) - set(SKIP),
                                                   (set(TABLE) | set(SKIP)) - set(PARAMS))
    assert not set(TABLE) & set(SKIP)
    assert set(BASE) == {name for name, cmd in COMMANDS.items() if [p for p in cmd.params if p.name != "help"]}
    for (cmd, key), p in PARAMS.items():
        if (cmd, key) in SKIP:
            assert p.param_type_name == "option" and p.is_flag, (cmd, key)  # only flags take no value


# ------------------------------------------------------------------ running a case
@pytest.fixture(scope="module")
def env(tmp_path_factory) -> Path:
    """The inputs: a scenario file (s.toml, 0.5 s), its result (cli-test.parquet) and metrics, a signing key, an
    empty directory."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "s.toml").write_text(GOOD.replace("duration = 2.0", "duration = 0.5"))
    assert main(["run", str(d / "s.toml"), "--out", str(d)]) == 0
    (d / "key").write_bytes(bytes(range(32)))
    (d / "adir").mkdir()
    return d


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _resolve(v: Any, env: Path, cwd: Path, port: int) -> Any:
    if isinstance(v, bool) or (isinstance(v, str) and v.startswith("--")):
        return v
    words = {"@scenario": env / "s.toml", "@result": env / "cli-test.parquet", "@key": env / "key",
             "@dir": env / "adir", "@env": env, "@missing": cwd / "no-such-file.toml",
             "@under-file": env / "s.toml" / "sub", "@port": port}
    for word, path in words.items():
        v = v.replace(word, str(path))
    return v


def _argv(cmd: str, args: dict[str, Any]) -> list[str]:
    argv = [cmd]
    for p in COMMANDS[cmd].params:
        v = args.get(_key(p))
        if v is None:
            continue
        if p.param_type_name == "argument":
            argv.append(v)
        elif p.is_flag:
            argv.append(v if isinstance(v, str) else _key(p))
        else:
            argv += [_key(p), v]
    return argv


def _snapshot(*roots: Path) -> dict[str, tuple[int, int, int]]:
    out = {}
    for root in roots:
        for p in [root, *root.rglob("*")]:
            st = p.lstat()
            out[str(p)] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


class _Hang(BaseException):
    """A case ran past HANG_S."""


def _on_alarm(signum: int, frame: Any) -> None:
    raise _Hang()


def _run(argv: list[str]) -> int:
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(HANG_S)
    try:
        return main(argv)
    except _Hang:
        pytest.fail(f"{argv} ran past {HANG_S} s (a hang, or work begun before its options were checked)")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("cmd, key, value, extra", _cases())
def test_a_bad_value_is_refused_before_anything_runs(env, tmp_path, monkeypatch, capsys, cmd, key, value, extra):
    port = _free_port()
    monkeypatch.chdir(tmp_path)
    args = {k: _resolve(v, env, tmp_path, port) for k, v in {**BASE[cmd], key: value, **extra}.items()}
    argv = _argv(cmd, args)
    before = _snapshot(env, tmp_path)
    rc = _run(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    if (cmd, key, value) in VALID:
        assert rc == 0, err
        return
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, (argv, rc, err)
    assert len(lines) == 1, (argv, err)
    line = lines[0]
    if PARAMS[(cmd, key)].param_type_name == "option":
        names = [key]
        if key == "--set" and value.partition("=")[0]:  # a field's bad value names the field
            names.append(value.partition("=")[0].split(".")[0])
        assert any(n in line for n in names), (argv, line)
    else:  # "error: FILE: ..." or typer's "error: Invalid value for 'FILE': ..."
        names = (key, *ARG_FIELD.get((cmd, key), ()))
        assert any(re.match(rf"error: (invalid value for '{n}'|{n}\b)", line, re.I) for n in names), (argv, line)
    assert _snapshot(env, tmp_path) == before, f"{argv} wrote {set(_snapshot(env, tmp_path)) ^ set(before)}"
    assert stat.S_ISCHR(os.lstat("/dev/null").st_mode)


@pytest.mark.parametrize("cmd", sorted(COMMANDS))
def test_an_unknown_option_is_one_line(capsys, cmd):
    assert main([cmd, "--no-such-option"]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--no-such-option" in lines[0], lines


def test_a_flag_that_needs_another_is_refused(capsys):
    assert _run(["bench", "--lenient"]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--lenient" in lines[0] and "--check" in lines[0], lines
