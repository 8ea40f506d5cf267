"""Studies at scale: grid sweeps (expansion, names, Monte Carlo at every point, the report's sweep table),
runs written as they finish and resumed after a kill, and Dask (a LocalCluster gives the serial bits; a
killed worker loses no run)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import marinesmc
from marinesmc.cli import main
from marinesmc.errors import ScenarioError
from marinesmc.studies.engine import DONE_DIR

BASE = textwrap.dedent("""
    name = "b"
    [vehicle]
    model = "cybership2"
    [timing]
    duration = 2.0
    plant_rate_hz = 100
    control_rate_hz = 50
    [reference]
    kind = "constant"
    value = { x = 1.0, y = 0.5 }
    [controller]
    kind = "pid"
    kp = { x = 40, y = 40, psi = 10 }
    kd = { x = 60, y = 60, psi = 8 }
""")


def _study(tmp_path: Path, sweep: str, extra: str = "", name: str = "sw") -> Path:
    (tmp_path / "base.toml").write_text(BASE)
    p = tmp_path / f"{name}.toml"
    p.write_text(f'name = "{name}"\nbase = "base.toml"\n{extra}\n[sweep]\n{sweep}\n[[variants]]\nname = "a"\n'
                 '[[variants]]\nname = "b"\nset = { "controller.ki.x" = 2.0 }\n')
    return p


def test_a_sweep_expands_to_the_cartesian_product_with_named_runs(tmp_path):
    p = _study(tmp_path, '"controller.kp.x" = [10, 20, 40]\n"controller.kd.x" = { logspace = [1.0, 100.0, 3] }\n'
               '"controller.kd.y" = { linspace = [0.0, 1.0, 2] }')
    scs = marinesmc.load_study(p)
    assert len(scs) == 2 * 3 * 3 * 2
    first = scs[0]
    assert first.name == "sw.a-kp.x=10,kd.x=1,kd.y=0"  # the shortest suffixes that tell the axes apart
    assert [s.controller.kd["x"] for s in scs[:6:2]] == pytest.approx([1.0, 10.0, 100.0])
    assert scs[1].controller.kd["y"] == 1.0
    last = scs[-1]
    assert last.name == "sw.b-kp.x=40,kd.x=100,kd.y=1" and last.controller.ki["x"] == 2.0
    sw = last.options["sweep"]
    assert sw["point"] == {"controller.kp.x": 40, "controller.kd.x": pytest.approx(100.0), "controller.kd.y": 1.0}
    assert sw["index"] == 17 and sw["points"] == 18 and sw["log_axes"] == ["controller.kd.x"]
    assert len({s.name for s in scs}) == len(scs)


def test_a_sweep_with_monte_carlo_draws_at_every_point_and_the_report_averages_them(tmp_path):
    p = _study(tmp_path, '"controller.kp.x" = [20, 80]',
               '[monte_carlo]\nruns = 3\nseed = 4\n[monte_carlo.vary]\n"initial.eta" = { choice = [[0, 0, 0], '
               '[0.5, 0, 0]] }')
    scs = marinesmc.load_study(p)
    assert [s.name for s in scs[:4]] == ["sw.a-kp.x=20-mc0", "sw.a-kp.x=20-mc1", "sw.a-kp.x=20-mc2",
                                         "sw.a-kp.x=80-mc0"]
    # the same draws at every point (common random numbers)
    assert [s.initial.eta for s in scs[:3]] == [s.initial.eta for s in scs[3:6]]
    out = tmp_path / "out"
    assert main(["reproduce", str(p), "--out", str(out), "--jobs", "1"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    from marinesmc.studies.comparisons import sweep_table

    keys, mc, rows = sweep_table(doc["records"], doc["runs"], "sw")
    assert keys == ["controller.kp.x"] and mc == ("ss_position_rmse", "xy")
    vals = {r["scenario"]: r["value"] for r in doc["records"] if (r["metric"], r["channel"]) == mc}
    row = next(r for r in rows if r["variant"] == "a" and r["point"]["controller.kp.x"] == 80)
    assert row["n"] == 3 and row["value"] == pytest.approx(sum(vals[f"sw.a-kp.x=80-mc{i}"] for i in range(3)) / 3)
    page = (out / "index.html").read_text()
    assert 'id="sweep-sw"' in page and (out / "figures" / "sweep_sw.png").is_file()


@pytest.mark.parametrize("sweep,field", [
    ('"controller.kp.x" = { logspace = [0.0, 10.0, 3] }', "sweep"),
    ('"controller.kp.x" = { linspace = [0.0, 10.0, 2.5] }', "sweep"),
    ('"controller.kp.x" = { linspace = [0.0, 10.0, 3], logspace = [1.0, 10.0, 3] }', "sweep"),
    ('"controller.kp.x" = []', "sweep"),
    ('"controller.kpp.x" = [1, 2]', "controller.kpp"),
])
def test_bad_sweeps_are_one_line_naming_the_field(tmp_path, sweep, field):
    with pytest.raises(ScenarioError) as ei:
        marinesmc.load_study(_study(tmp_path, sweep))
    assert ei.value.field.startswith(field) and "\n" not in ei.value.message


def _records(out: Path) -> list[dict]:
    return json.loads((out / "metrics.json").read_text())["records"]


@pytest.mark.slow
def test_a_killed_study_resumes_to_the_same_records_and_skips_what_was_done(tmp_path):
    p = _study(tmp_path, '"controller.kp.x" = [10, 20, 40, 80]', name="rs")
    (tmp_path / "base.toml").write_text(BASE.replace("duration = 2.0", "duration = 200.0"))
    whole = tmp_path / "whole"
    assert main(["reproduce", str(p), "--out", str(whole), "--jobs", "1"]) == 0
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "marinesmc", "reproduce", str(p), "--out", str(out),
                             "--jobs", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    done = out / DONE_DIR
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if done.is_dir() and len(list(done.glob("[!.]*.json"))) >= 2:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = {f.name: f.stat().st_mtime_ns for f in done.glob("[!.]*.json")}
    assert 2 <= len(finished) < 8 and not (out / "metrics.json").exists()
    assert main(["reproduce", str(p), "--out", str(out), "--jobs", "1", "--resume"]) == 0
    assert _records(out) == _records(whole)  # same records, same order
    for name, mtime in finished.items():  # the finished runs were not run again
        assert (done / name).stat().st_mtime_ns == mtime
    assert len(list(done.glob("[!.]*.json"))) == 8
    assert not list(done.glob(".*.tmp.json"))  # what the killed command was writing is gone
    # a changed scenario is not a finished run: with another gain every run is run again
    changed = BASE.replace("duration = 2.0", "duration = 200.0").replace("psi = 8", "psi = 9")
    (tmp_path / "base.toml").write_text(changed)
    assert main(["reproduce", str(p), "--out", str(out), "--jobs", "1", "--resume"]) == 0
    assert all((done / n).stat().st_mtime_ns != m for n, m in finished.items())


def test_a_lost_time_series_is_run_again_on_resume(tmp_path, capsys):
    p = _study(tmp_path, '"controller.kp.x" = [10, 20]', name="ls")
    out = tmp_path / "out"
    assert main(["reproduce", str(p), "--out", str(out), "--jobs", "1"]) == 0
    before = _records(out)
    victim = out / "ls.a-kp.x_10.parquet"
    assert victim.is_file()
    victim.unlink()
    capsys.readouterr()
    assert main(["reproduce", str(p), "--out", str(out), "--jobs", "1", "--resume"]) == 0
    assert victim.is_file() and _records(out) == before
    assert "3 of 4 runs already finished, running 1" in capsys.readouterr().err


@pytest.mark.parametrize("value,text", [("local:0", "local:N"), ("local:x", "local:N"), ("cluster", "allowed")])
def test_a_bad_scheduler_is_one_line(tmp_path, capsys, value, text):
    rc = main(["reproduce", "cybership2-pid-station", "--out", str(tmp_path), "--scheduler", value])
    err = capsys.readouterr().err
    assert rc == 2 and "--scheduler" in err and text in err and "Traceback" not in err


dask = pytest.importorskip("distributed", reason="Dask is an optional extra (marinesmc[dask])")


@pytest.fixture(scope="module")
def client():
    import logging

    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR, memory_limit=0)
    with Client(cluster) as c:
        yield c
    cluster.close()


def _small_study(tmp_path: Path) -> list:
    return marinesmc.load_study(_study(tmp_path, '"controller.kp.x" = [10, 20, 40]', name="dk"))


@pytest.mark.slow
def test_a_dask_cluster_gives_the_serial_records_bit_for_bit(tmp_path, client):
    from marinesmc.studies.engine import run_many

    scs = _small_study(tmp_path)
    serial = run_many(scs, jobs=1)
    assert run_many(scs, scheduler=client).records == serial.records
    out = tmp_path / "out"
    assert main(["reproduce", *[str(tmp_path / "dk.toml")], "--out", str(out), "--scheduler",
                 client.scheduler.address]) == 0
    assert _records(out) == serial.records


@pytest.mark.slow
def test_a_killed_dask_worker_loses_no_run(tmp_path, client):
    """A worker dies while it runs a simulation: Dask runs it again on a worker that lives (the nanny starts a
    new one), and every record is there, equal to the serial run's."""
    from marinesmc.studies.engine import run_many, run_records

    scs = [marinesmc.load_scenario(s, {"timing.duration": 60.0}) for s in _small_study(tmp_path)]
    serial = run_many(scs, jobs=1)
    pids = client.run(os.getpid)
    futs = [client.submit(run_records, sc.to_dict(), False, pure=False) for sc in scs]
    deadline = time.monotonic() + 120
    victim = None
    while victim is None and time.monotonic() < deadline:
        busy = {w: t for w, t in client.processing().items() if t}
        if busy:
            victim = next(iter(busy))
        time.sleep(0.01)
    assert victim is not None
    os.kill(pids[victim], signal.SIGKILL)  # the worker process dies at once, mid-run
    outs = client.gather(futs)
    assert [r for recs, _, _ in outs for r in recs] == serial.records


@pytest.mark.parametrize("extra,where", [
    ('[monte_carlo]\nruns = 2\n[monte_carlo.vary]\n"controller.kp.x" = { uniform = [30.0, 31.0] }', "monte_carlo.vary"),
    ('set = { "controller.kp" = { x = 5.0 } }', "set"),
])
def test_a_swept_path_that_something_else_sets_is_refused(tmp_path, extra, where):
    with pytest.raises(ScenarioError) as ei:
        marinesmc.load_study(_study(tmp_path, '"controller.kp.x" = [10, 80]', extra))
    assert ei.value.field == "sweep.controller.kp.x" and where in ei.value.message


def test_a_two_axis_sweep_over_list_values_is_drawn(tmp_path):
    p = _study(tmp_path, '"initial.eta" = [[0, 0, 0], [0.5, 0, 0]]\n"controller.kp.x" = [10, 80]', name="la")
    out = tmp_path / "out"
    assert main(["reproduce", str(p), "--out", str(out), "--jobs", "1"]) == 0
    assert (out / "figures" / "sweep_la.png").is_file()


def test_a_rerun_removes_the_old_finished_entry_before_it_writes(tmp_path):
    """A run killed between its Parquet file and its .done entry leaves no entry of an older scenario."""
    from marinesmc.studies import engine
    from marinesmc.studies.engine import run_key, run_to_dir

    sc = marinesmc.load_study(_study(tmp_path, '"controller.kp.x" = [10]', name="st"))[0]
    out = tmp_path / "out"
    run_to_dir(sc.to_dict(), str(out), False, True, run_key(sc, True))
    entry = out / DONE_DIR / "st.a-kp.x_10.json"
    assert entry.is_file()
    changed = marinesmc.load_scenario(sc.to_dict(), {"controller.kd.x": 1.0})
    orig = engine._simulate_one
    try:
        def killed(*a, **k):
            raise KeyboardInterrupt
        engine._simulate_one = killed
        with pytest.raises(KeyboardInterrupt):
            run_to_dir(changed.to_dict(), str(out), False, True, run_key(changed, True))
    finally:
        engine._simulate_one = orig
    assert not entry.exists()
