"""Command line: ``marinesmc list | vehicles | run | reproduce | tune | report | plot | export | mavlink-control |
mavlink-sim | bench``.

Exit codes: 0 success, 2 bad input (one line naming the field), 1 numerical failure (one line
with the time and state where it happened). No traceback is printed for either.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from marinesmc._io import write_text_atomic
from marinesmc._pool import default_jobs
from marinesmc._version import __version__
from marinesmc.errors import LinkError, NumericalError, ScenarioError, SearchError

# typer >= 0.2x vendors click; find its usage-error class without importing click itself
_UsageError = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError")
_ClickException = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
    help="Robust motion control of marine vehicles: simulate, measure and reproduce published controllers.",
)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)
console = Console(highlight=False, soft_wrap=True)


class _Bar:
    """The study engine's progress as a rich progress bar on stderr (nothing where stderr is no terminal)."""

    def __init__(self, prog, title: str) -> None:
        self.prog, self.title, self.task = prog, title, None

    def start(self, total: int, done: int) -> None:
        if done:  # resumed: say how much is left, whether or not a bar is drawn
            err_console.print(f"{done} of {total} runs already finished, running {total - done}", markup=False)
        self.task = self.prog.add_task(self.title, total=total, completed=done)

    def running(self, name: str) -> None:
        self.prog.update(self.task, description=f"{self.title}: {name}")

    def finished(self, name: str) -> None:
        self.prog.advance(self.task)


def _study(scenarios: list, out: Path, title: str, jobs: int = 1, **kw) -> tuple[list[dict], list[dict], list]:
    """:func:`marinesmc.studies.engine.run_study` with a progress bar titled ``title``."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from marinesmc.studies.engine import run_study

    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), console=err_console, transient=False, disable=not err_console.is_terminal,
    ) as prog:
        return run_study(scenarios, out, jobs, progress=_Bar(prog, title), **kw)


def _path(text: str) -> Path:
    """A path option's or argument's value: an empty one (an unset shell variable, say) is refused, not read as
    the current directory."""
    if not text:
        raise typer.BadParameter("an empty path: give a file or directory name")
    return Path(text)


def _out_dir(out: Path, create: bool = True) -> Path:
    """--out as an output directory: an existing directory, or one that can be created (here, unless ``create``
    is False: then the command creates it when it writes, after every other check)."""
    if not create:
        if out.exists() or out.is_symlink():
            if not out.is_dir():
                raise ScenarioError("--out", f"{out} is not a directory")
            return out
        above = next((a for a in out.absolute().parents if a.exists()), None)
        if above is not None and not above.is_dir():
            raise ScenarioError("--out", f"cannot create {out}: {above} is not a directory")
        if above is not None and not os.access(above, os.W_OK | os.X_OK):
            raise ScenarioError("--out", f"cannot create {out}: {above} is not writable")
        return out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError("--out", f"cannot create {out}: {exc.strerror or exc}") from None
    if not out.is_dir():
        raise ScenarioError("--out", f"{out} is not a directory")
    return out


def _write_outputs(out: Path, records: list[dict], runs: list[dict], wall: float) -> None:
    import platform

    import numba

    from marinesmc.analysis.metrics import summarize, write_metrics

    summary = summarize(records)
    if summary:  # Monte Carlo studies: statistics per study.variant, metric and channel
        write_text_atomic(out / "summary.json", json.dumps({"groups": summary}, indent=1, allow_nan=False))
    write_metrics(out / "metrics.json", records, {
        "runs": runs, "numba_version": numba.__version__, "wall_time_s": wall,
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs ({platform.node()})",
        "python_version": platform.python_version(),
    })


#: --max-memory of the commands that run scenarios
_MaxMemory = Annotated[float | None, typer.Option(
    "--max-memory", min=0.001, help="memory budget of one run in GiB (log, noise, delay lines; default 4, or "
                                    "$MARINESMC_MAX_MEMORY_GIB)")]


#: --export of the commands that run scenarios
_Export = Annotated[str | None, typer.Option(
    "--export", help="also export each Parquet result beside it: mcap (<name>.mcap), ros2bag (<name>_ros2bag/) or "
                     "csv (<name>.csv); see 'marinesmc export'")]


#: --start-time of export, and of run and reproduce for their --export
_StartTime = Annotated[str | None, typer.Option(
    "--start-time", help="absolute time of t = 0 in the export: ISO 8601 with a UTC offset (2026-05-01T12:00:00Z, "
                         "2026-05-01T14:00:00+02:00) or Unix seconds (1777636800.5); sets the MCAP / bag stamps and "
                         "the CSV's time_unix column (default 0: 1970-01-01T00:00:00Z, stamps = simulation time)")]


def _start_time(start_time: str | None, to: str | None) -> None:
    """--start-time: refused before anything runs (a bad value, or one without --export)."""
    if start_time is None:
        return
    if to is None:
        raise ScenarioError("--start-time", "sets the time of the --export files: goes with --export")
    from marinesmc.bridges.export import start_time_ns

    start_time_ns(start_time, to=to)


def _exported(out: Path, runs: list[dict], to: str, skip_unmappable: bool = False,
              start_time: str | None = None) -> None:
    """--export: export every written result in ``out`` and say so (and which could not map onto ROS messages)."""
    from marinesmc.bridges.export import export_runs

    written, skipped = export_runs(out, runs, to, skip_unmappable, start_time=start_time)
    console.print(f"exported {len(written)} result{'' if len(written) == 1 else 's'} ({to}) beside the Parquet files")
    if skipped:
        err_console.print(f"not exported to {to} (their dofs do not map onto nav_msgs/Odometry; use --export csv): "
                          f"{', '.join(skipped)}", markup=False)


def _set_memory(gib: float | None) -> None:
    """--max-memory: the budget of every run of this command, worker processes included (environment)."""
    if gib is not None:
        if not math.isfinite(gib):  # the option's range refuses the rest
            raise ScenarioError("--max-memory", f"must be a finite number of GiB, got {gib}")
        os.environ["MARINESMC_MAX_MEMORY_GIB"] = repr(float(gib))


@app.command("list")
def list_cmd() -> None:
    """List the built-in studies and scenarios, one id per line with a short description."""
    from marinesmc.scenario.ids import builtin_scenarios, builtin_studies, describe

    default = set(builtin_studies(default_only=True))
    for sid in builtin_studies():
        typer.echo(f"{sid}\t{'study' if sid in default else 'study (run when named)'}\t{describe(sid)[1]}")
    for sid in builtin_scenarios():
        typer.echo(f"{sid}\tscenario\t{describe(sid)[1]}")


@app.command("vehicles")
def vehicles_cmd() -> None:
    """List the shipped vehicle files (for vehicle.file) and the registered vehicle models."""
    from marinesmc.vehicles import MODELS
    from marinesmc.vehicles import files as vehicle_files

    for name, path in vehicle_files.shipped().items():
        data, _ = vehicle_files.read(path)
        typer.echo(f"{name}	file ({data['model']})	{data.get('description', '')}")
    for name, info in MODELS.items():
        typer.echo(f"{name}	model ({info.structure})	{info.description}")


_Plugin = Annotated[list[Path] | None, typer.Option(
    "--plugin", parser=_path, help="a plugin file (.py) whose blocks are included; repeat for several")]


def _load_plugins(plugins: list[Path] | None) -> None:
    from marinesmc.blocks import load_plugin

    for p in plugins or []:
        load_plugin(Path(p).resolve(), "--plugin")


@app.command("describe")
def describe_cmd(
    kind: Annotated[str, typer.Argument(help="a controller, observer, vehicle model, reference or fault kind "
                                        "(e.g. pid, fdo, fossen6, helix, thruster_loss)")],
    plugin: _Plugin = None,
) -> None:
    """Print the fields of one kind: path, type, unit, default, allowed values and meaning (for a vehicle model:
    its DOFs, velocities and inputs with units, the parameters of its default variant and its options)."""
    from marinesmc.scenario.reference import describe

    _load_plugins(plugin)
    for d in describe(kind):
        console.print(f"[bold]{d.what} {d.name}[/bold]: {d.description}", highlight=False)
        if d.what == "vehicle model":
            for name, unit, value in d.rows:
                typer.echo(f"  {name}" + (f" [{unit}]" if unit else "") + (f" = {value}" if value else ""))
            continue
        for r in d.rows:
            if r.name == "kind":
                continue
            unit = f" [{r.unit}]" if r.unit else ""
            allowed = f"; {r.allowed}" if r.allowed and not r.allowed.startswith('"') else ""
            typer.echo(f"  {r.path}{unit}: {r.type}, default {r.default}{allowed}")
            if r.description:
                typer.echo(f"      {r.description}")
        if any("{" in (r.unit or "") for r in d.rows):
            typer.echo("  (units in braces are the vehicle's, by DOF: {dof} m or rad, {vel} m/s or rad/s, {force} N or "
                       "N*m, {input} the input channel's)")


@app.command("schema")
def schema_cmd(
    study: Annotated[bool, typer.Option("--study", help="the schema of a study file instead of a scenario's")] = False,
    plugin: _Plugin = None,
) -> None:
    """Print the JSON Schema (draft 2020-12) of a scenario file, or of a study file with --study, for editors:
    descriptions, units, defaults, ranges, unknown keys refused, every registered controller and observer."""
    import json

    from marinesmc.scenario.reference import json_schema

    _load_plugins(plugin)
    sys.stdout.write(json.dumps(json_schema(study=study), indent=1) + "\n")


@app.command("run")
def run_cmd(
    file: Annotated[str, typer.Argument(help="scenario file (TOML, YAML or JSON) or built-in id")],
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a field: key=value (TOML literal)")] = None,
    out: Annotated[Path, typer.Option("--out", parser=_path, help="output directory")] = Path("marinesmc-run"),
    params: Annotated[Path | None, typer.Option("--params", parser=_path, help="apply the best parameters of a "
                                                "tune.json (written by 'marinesmc tune'); --set still overrides "
                                                "them")] = None,
    max_memory: _MaxMemory = None,
    export_: _Export = None,
    start_time: _StartTime = None,
) -> None:
    """Run one scenario; write DIR/<scenario>.parquet and merge its records into DIR/metrics.json (the runs of
    other names already there are kept; a run of the same name is replaced)."""
    from marinesmc.bridges.export import check_format, check_scenarios
    from marinesmc.scenario.ids import load_scenario
    from marinesmc.scenario.load import parse_set

    _set_memory(max_memory)
    t0 = time.perf_counter()
    overrides = {}
    if params is not None:
        from marinesmc.studies.tune import read_params

        overrides.update(read_params(params))
    overrides.update(parse_set(set_ or []))
    sc = load_scenario(file, overrides)
    if export_ is not None:  # refused before anything runs
        check_scenarios([sc], check_format(export_, "--export"))
    _start_time(start_time, export_)
    out = _out_dir(out)
    from marinesmc.studies.engine import earlier_runs, merge_runs

    before = earlier_runs(out)  # the runs already in --out stay; one of the same name is replaced
    try:
        records, runs, _ = _study([sc], out, "run")
    except BaseException:  # failed or interrupted: the earlier runs stay described, this one (its files may be
        # half rewritten) not
        if before[1] and not (out / "metrics.json").exists():  # the study had begun: it removed the file
            rest = merge_runs(before, [], [{"scenario": sc.name, "fleet": sc.name}])
            _write_outputs(out, rest[0], rest[1][:-1], time.perf_counter() - t0)
        raise
    wall = time.perf_counter() - t0
    records, all_runs = merge_runs(before, records, runs)
    _write_outputs(out, records, all_runs, wall)
    kept = len(all_runs) - len(runs)
    console.print(f"wrote {', '.join(str(out / r['file']) for r in runs)} and {out / 'metrics.json'}"
                  + (f" (with {kept} earlier run{'s' if kept != 1 else ''})" if kept else "") + f" ({wall:.2f} s)")
    if export_ is not None:
        _exported(out, runs, export_, start_time=start_time)


@app.command("reproduce")
def reproduce_cmd(
    ids: Annotated[list[str] | None, typer.Argument(
        help="built-in study or scenario ids, or study/scenario files (default: every built-in one "
             "except the studies marked default = false, such as the Monte Carlo studies)")] = None,
    out: Annotated[Path, typer.Option("--out", parser=_path, help="output directory")] = Path("marinesmc-report"),
    jobs: Annotated[int, typer.Option("--jobs", min=0, max=512,
                                      help="worker processes (0: one per usable core, at most 8)")] = 0,
    series: Annotated[bool, typer.Option("--series/--no-series", help="write each run's Parquet time series "
                                         "(--no-series: metrics, summary and report only, no figures; for "
                                         "large Monte Carlo studies)")] = True,
    max_memory: _MaxMemory = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="where the runs execute: processes (default: a local pool of --jobs), local:N (a Dask "
                            "LocalCluster of N workers) or tcp://HOST:PORT (a running Dask scheduler); Dask needs "
                            "pip install 'marinesmc[dask]'")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="skip the runs that an earlier command finished in --out "
                                         "with the same resolved scenario, package version and plugins")] = False,
    export_: _Export = None,
    start_time: _StartTime = None,
) -> None:
    """Run built-in studies and scenarios (all by default) or study/scenario files; write metrics.json,
    Parquet files, the papers' figures, summary.json for Monte Carlo studies, and index.html. Each run is
    written as it finishes, so an interrupted command can be resumed (--resume)."""
    from marinesmc.scenario.ids import builtin_scenarios, builtin_studies, load_runs

    if export_ is not None:
        from marinesmc.bridges.export import check_format

        check_format(export_, "--export")
        if not series:
            raise ScenarioError("--export", "exports the Parquet time series, which --no-series does not write")
    _start_time(start_time, export_)
    _set_memory(max_memory)
    t0 = time.perf_counter()
    ids = list(ids or [])
    if not ids:
        ids = builtin_studies(default_only=True) + builtin_scenarios()
    scenarios = []
    for sid in ids:
        runs = load_runs(sid)
        if runs is None:
            raise ScenarioError("ID", f"{sid!r} is not a built-in study or scenario (see 'marinesmc list') "
                                      "nor a study or scenario file")
        scenarios.extend(runs)
    from marinesmc.studies.executors import check_scheduler

    check_scheduler(scheduler)
    out = _out_dir(out)
    jobs = jobs or default_jobs()
    records, runs, figs = _study(scenarios, out, "reproduce", jobs, record_failures=True, figures=series,
                                 series=series, scheduler=scheduler, resume=resume, consume=True)
    wall = time.perf_counter() - t0
    _write_outputs(out, records, runs, wall)
    del records  # the report reads them back from disk: not two copies of a large study at once
    from marinesmc.studies.report import render

    page = render(out)
    console.print(f"{len(runs)} scenarios -> {out / 'metrics.json'}; {len(figs)} figures in {out / 'figures'}")
    console.print(f"report: {page}")
    if export_ is not None:  # results that do not map onto ROS messages (the hydrofoil's) are skipped, named
        _exported(out, runs, export_, skip_unmappable=True, start_time=start_time)
    failed = [r for r in runs if r.get("failed")]
    for r in failed:
        tag = "expected" if r["expected_failure"] else "UNEXPECTED"
        err_console.print(f"{tag} failure: {r['failed']}", markup=False)
    console.print(f"wall time {wall:.2f} s")
    if any(not r["expected_failure"] for r in failed):
        raise typer.Exit(1)


@app.command("tune")
def tune_cmd(
    target: Annotated[str, typer.Argument(help="built-in scenario or study id, or a scenario or study file")],
    param: Annotated[list[str], typer.Option("--param", help="PATH=LO:HI[:log|:int], e.g. controller.kp.x=10:300:log "
                                             "(repeat for each parameter)")],
    objective: Annotated[str, typer.Option("--objective", help="expression over metric.channel records, e.g. "
                                           "'ss_rmse.x + ss_rmse.y + 1e-6 * control_energy.X'")],
    trials: Annotated[int, typer.Option("--trials", min=1, help="finished trials to reach")] = 20,
    seed: Annotated[int, typer.Option("--seed", min=0, max=2**32 - 1, help="seed of Optuna's TPE sampler")] = 0,
    statistic: Annotated[str, typer.Option("--statistic", help="over a study's runs: mean, or a percentile pNN "
                                           "(robust tuning over Monte Carlo draws)")] = "mean",
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a field of the target: key=value")] = None,
    jobs: Annotated[int, typer.Option("--jobs", min=0, max=512,
                                      help="worker processes (0: one per usable core, at most 8)")] = 0,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="processes, local:N or tcp://HOST:PORT "
                                                  "(see reproduce)")] = None,
    storage: Annotated[str | None, typer.Option("--storage", help="Optuna storage URL, e.g. sqlite:///tune.db: "
                                                "the search goes on from its trials")] = None,
    study_name: Annotated[str | None, typer.Option("--study-name", help="the Optuna study's name in --storage "
                                                   "(default: marinesmc-TARGET)")] = None,
    out: Annotated[Path, typer.Option("--out", parser=_path, help="output directory")] = Path("marinesmc-tune"),
) -> None:
    """Tune parameters of a scenario or study with Optuna (pip install 'marinesmc[tune]'); write DIR/tune.json
    (best parameters, best value, the default's value, every trial) and DIR/tune.html."""
    from marinesmc.scenario.load import parse_set
    from marinesmc.studies.tune import tune

    t0 = time.perf_counter()
    res = tune(target, list(param), objective, trials=trials, seed=seed, statistic=statistic, scheduler=scheduler,
               jobs=jobs, storage=storage, study_name=study_name, out=_out_dir(out, create=False),
               overrides=parse_set(set_ or []) or None)
    best = ", ".join(f"{k} = {v:.6g}" for k, v in res.best_params.items())
    console.print(f"best {res.best_value:.6g} (the target's own gains: {res.baseline:.6g}) with {best}")
    extra = " ".join(f"--set {a}" for a in (set_ or []))
    console.print(f"run it: marinesmc run {target} --params {out / 'tune.json'}" + (f" {extra}" if extra else "")
                  + f"\n    or: marinesmc run {target} " + " ".join(f"--set {a}" for a in res.set_args())
                  + (f" {extra}" if extra else ""))
    console.print(f"wrote {out / 'tune.json'} and {out / 'tune.html'} ({time.perf_counter() - t0:.1f} s)")


@app.command("benchmark")
def benchmark_cmd(
    controllers: Annotated[list[str] | None, typer.Argument(
        help="controllers: a registered kind (pid), a plugin file (my_pd.py, or my_pd.py:kind) or an entrant file "
             "(.toml: name, plugins, a [controller] table, [tasks.<task>] tables; a Python controller too)")] = None,
    tasks: Annotated[str | None, typer.Option("--tasks", help="comma-separated task names (default: all; see "
                                              "docs: the benchmark)")] = None,
    draws: Annotated[int | None, typer.Option("--draws", help="held-out evaluation draws per task")] = None,
    trials: Annotated[int | None, typer.Option("--trials", help="Optuna trials per search")] = None,
    seeds: Annotated[int | None, typer.Option("--seeds", help="searches per controller and task (seeds 0 to S-1)")
                     ] = None,
    tuning_draws: Annotated[int | None, typer.Option("--tuning-draws", help="draws per tuning trial")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="the quick budget: fewer draws, trials and seeds")] = False,
    builtin: Annotated[bool, typer.Option("--builtin", help="benchmark the built-in controllers (the shipped "
                                          "leaderboard) besides those given")] = False,
    shipped: Annotated[bool, typer.Option("--shipped/--no-shipped", help="rank the shipped leaderboard's "
                                          "controllers beside those given, on the same draws")] = True,
    jobs: Annotated[int, typer.Option("--jobs", min=0, max=512,
                                      help="worker processes (0: one per usable core, at most 8)")] = 0,
    scheduler: Annotated[str | None, typer.Option("--scheduler", help="processes, local:N or tcp://HOST:PORT "
                                                  "(see reproduce)")] = None,
    out: Annotated[Path, typer.Option("--out", parser=_path, help="output directory: benchmark.json, benchmark.html; "
                                      "finished searches are kept there, so a rerun resumes")
                   ] = Path("marinesmc-benchmark"),
) -> None:
    """Tune every controller on every task of the standard suite under the same budget, evaluate it on held-out
    Monte Carlo draws and rank them with confidence; writes DIR/benchmark.json and DIR/benchmark.html."""
    from marinesmc.studies import benchmark as bm

    names = [t.strip() for t in tasks.split(",")] if tasks is not None else list(bm.task_files())
    if not names or any(not t for t in names):
        raise ScenarioError("--tasks", f"comma-separated task names; the tasks: {', '.join(bm.task_files())}")
    task_specs = [bm.load_task(t) for t in names]
    es = bm.entrants(list(controllers or []))
    if builtin:
        have = {e.name for e in es}
        es = [e for e in bm.builtin_entrants() if e.name not in have] + es
    d0, td0, t0, s0 = bm.QUICK if quick else bm.FULL
    budget = bm.Budget(draws if draws is not None else d0, tuning_draws if tuning_draws is not None else td0,
                       trials if trials is not None else t0, seeds if seeds is not None else s0)
    budget.check()
    from marinesmc._io import check_output
    from marinesmc.studies.executors import check_scheduler

    check_scheduler(scheduler, "--scheduler")
    if not es:
        raise ScenarioError("CONTROLLERS", "give at least one controller, or --builtin")
    outd = _out_dir(out, create=False)  # made when the first search is kept, after every check
    for p in (outd / "benchmark.json", outd / "benchmark.html"):
        check_output(p)
    doc = bm.run_benchmark(es, task_specs, budget, out=outd, jobs=jobs, scheduler=scheduler,
                           progress=lambda s: err_console.print(f"benchmark {s}", markup=False),
                           against=bm.shipped() if shipped and not builtin else None)
    j, doc = bm.write(doc, outd)
    from marinesmc._io import write_text_atomic
    from marinesmc.studies.report import benchmark_html

    h = write_text_atomic(outd / "benchmark.html", benchmark_html(doc))
    for r in doc["summary"]:
        console.print(f"{r['name']}: mean rank {r['mean_rank']:.2f} over {r['tasks']} tasks", highlight=False)
    console.print(f"wrote {j} and {h} ({doc['wall_time_s']:.1f} s)")


@app.command("report")
def report_cmd(
    directory: Annotated[Path, typer.Argument(parser=_path, metavar="DIR", help="output directory of 'marinesmc "
                                              "reproduce'")] = Path("marinesmc-report"),
) -> None:
    """Rebuild DIR/index.html from the saved results in DIR, without rerunning anything."""
    from marinesmc.studies.report import render

    t0 = time.perf_counter()
    page = render(directory)
    console.print(f"report: {page} ({time.perf_counter() - t0:.2f} s)")


@app.command("export")
def export_cmd(
    result: Annotated[Path, typer.Argument(parser=_path, help="a result Parquet file written by run or reproduce")],
    to: Annotated[str, typer.Option("--to", help="mcap (one file: Foxglove, PlotJuggler), ros2bag (a rosbag2 "
                                    "directory: MCAP + metadata.yaml) or csv (units in the header; provenance "
                                    "JSON beside it)")],
    out: Annotated[Path | None, typer.Option("--out", parser=_path, help="output file (mcap, csv) or bag directory "
                                             "(ros2bag); default: beside RESULT")] = None,
    frame: Annotated[str | None, typer.Option("--frame", help="enu: REP 103 world ENU / body FLU, frame ids map "
                                              "and base_link (the default of mcap and ros2bag; csv: columns "
                                              "converted and renamed, e.g. eta.east); ned: the package's NED / FRD "
                                              "values, map_ned and base_link_frd (the default of csv)")] = None,
    start_time: _StartTime = None,
) -> None:
    """Export a result to MCAP (with a Foxglove layout beside it) or a ROS 2 bag (nav_msgs/Odometry, wrenches,
    thruster commands, provenance) or to CSV with units and frames in the header."""
    from marinesmc.bridges.export import export

    t0 = time.perf_counter()
    path = export(result, to, out, frame=frame, start_time=start_time)
    console.print(f"wrote {path} ({time.perf_counter() - t0:.2f} s)")


@app.command("plot")
def plot_cmd(
    results: Annotated[list[Path], typer.Argument(parser=_path, help="result Parquet files written by run or "
                                                 "reproduce (several: overlaid)")],
    signals: Annotated[list[str] | None, typer.Option("--signals", help="draw the columns matching this pattern "
                                                      "(shell-style, e.g. 'eta.*' or 'internals.thruster.u.*'; "
                                                      "repeat) instead of the usual panels")] = None,
    vs: Annotated[list[Path] | None, typer.Option("--vs", parser=_path, help="another result drawn over them for "
                                                  "comparison (repeat)")] = None,
    out: Annotated[Path | None, typer.Option("--out", parser=_path, help="FILE.png, .svg, .pdf or .html (an "
                                             "interactive page that works offline; pip install 'marinesmc[plot]'); "
                                             "default: a window where a display exists, else RESULT.png beside the "
                                             "first file")] = None,
) -> None:
    """Plot runs: pose against reference, tracking errors, commanded / deliverable / applied input, thruster
    commands, disturbance estimates against the truth, with fault events shaded."""
    from marinesmc.analysis.timeseries import plot_results

    t0 = time.perf_counter()
    path = plot_results(results, signals, vs or (), out)
    if path is not None:
        console.print(f"wrote {path} ({time.perf_counter() - t0:.2f} s)")


@app.command("bench")
def bench_cmd(
    c_ref: Annotated[Path | None, typer.Option("--c-ref", parser=_path, help="the external C program (rov6_ref.c) "
                                               "whose final state the packaged C reference must agree with "
                                               "(default: $MARINESMC_C_REF, else the development checkout's; none "
                                               "at hand: the agreement is not checked)")
                     ] = None,
    repeats: Annotated[int, typer.Option("--repeats", min=1, max=1000, help="timed repetitions (best is kept)")] = 9,
    check: Annotated[bool, typer.Option("--check", help="exit 1 where a checked figure misses its target")] = False,
    lenient: Annotated[bool, typer.Option("--lenient", help="with --check: the lenient targets (CI on shared "
                                          "machines); figures that cannot be measured are skipped")] = False,
    reproduce: Annotated[bool, typer.Option("--reproduce/--no-reproduce", help="time a whole reproduce from an "
                                            "empty cache and warm (about 1.5 minutes on 2 cores)")] = True,
) -> None:
    """Print speed figures against their targets, each block under the CPU it ran on: compile cost cold and
    warm, the cost of editing a plugin and rerunning, a whole reproduce cold and warm, loop cost per step against
    the packaged C reference (and its agreement with the external program where one is at hand), Controller.step
    cost, study throughput, the allocation guard."""
    from marinesmc.studies.bench import report_targets, run_bench

    if lenient and not check:
        raise ScenarioError("--lenient", "goes with --check")
    figures = run_bench(c_ref=c_ref, repeats=repeats, console=console, reproduce=reproduce)
    ok = report_targets(figures, console, lenient=lenient)
    if check and not ok:
        raise typer.Exit(1)


@app.command("mavlink-control")
def mavlink_control_cmd(
    scenario: Annotated[str, typer.Argument(help="scenario file or built-in id whose controller and observer run")],
    connect: Annotated[str, typer.Option("--connect", help="the vehicle's MAVLink link: udpin:HOST:PORT (listen, as "
                                         "for ArduSub/BlueOS's default stream to 14550), udpout:HOST:PORT, "
                                         "tcp:HOST:PORT or a serial device")] = "udpin:0.0.0.0:14550",
    rate: Annotated[float | None, typer.Option("--rate", help="control rate in Hz (default: the scenario's; the "
                                               "controller is built for it)")] = None,
    duration: Annotated[float | None, typer.Option("--duration", help="seconds of control after arming (default: "
                                                   "the scenario's duration)")] = None,
    timeout: Annotated[float, typer.Option("--timeout", help="neutral commands while the newest measurement is "
                                           "older than this (s)")] = 0.5,
    pwm_min: Annotated[float, typer.Option("--pwm-min", help="lowest PWM sent (us)")] = 1100.0,
    pwm_max: Annotated[float, typer.Option("--pwm-max", help="highest PWM sent (us)")] = 1900.0,
    channels: Annotated[str | None, typer.Option("--channels", help="RC channel of each thruster in the scenario's "
                                                 "order, e.g. 1,2,3,4,5,6,7,8 (the default)")] = None,
    reverse: Annotated[list[str] | None, typer.Option("--reverse", help="a thruster whose PWM is mirrored about "
                                                      "1500 us (a reversed propeller; repeat)")] = None,
    mode: Annotated[str, typer.Option("--mode", help="ArduSub flight mode set before arming")] = "MANUAL",
    skip_param_check: Annotated[bool, typer.Option("--skip-param-check", help="arm without checking that a motor "
                                                   "output passes each RC channel through (SERVOn_FUNCTION)")] = False,
    lockstep: Annotated[bool, typer.Option("--lockstep", help="answer each measurement instead of ticking on the "
                                           "clock (with 'marinesmc mavlink-sim --lockstep')")] = False,
    system: Annotated[int, typer.Option("--system", min=1, max=255, help="the vehicle's MAVLink system id")] = 1,
    max_late: Annotated[float, typer.Option("--max-late", min=0.0, max=1.0, help="warn when more than this fraction "
                                            "of the ticks run on a measurement one period old")] = 0.05,
    signing_key: Annotated[Path | None, typer.Option("--signing-key", parser=_path, help="MAVLink 2 signing: a file "
                                                     "with the 32-byte secret key (raw or 64 hex digits); unsigned "
                                                     "messages are dropped")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a field: key=value")] = None,
    out: Annotated[Path, typer.Option("--out", parser=_path, help="output directory (mavlink.tlog, "
                                      "mavlink-control.parquet)")] = Path("marinesmc-mavlink"),
) -> None:
    """Run a scenario's controller on a MAVLink vehicle (ArduSub, ArduSub SITL or 'marinesmc mavlink-sim'):
    set the mode, arm, send each thruster's PWM (RC_CHANNELS_OVERRIDE) or the wrench (MANUAL_CONTROL) at the
    control rate, then neutral commands and disarm. pip install 'marinesmc[mavlink]'."""
    from marinesmc.bridges.mavlink import read_signing_key, run_control
    from marinesmc.scenario.load import parse_set

    rep = run_control(scenario, connect, overrides=parse_set(set_ or []) or None, rate=rate, duration=duration,
                      timeout=timeout, pwm_range=(pwm_min, pwm_max), channels=channels, reverse=tuple(reverse or ()),
                      mode=mode, check_params=not skip_param_check, lockstep=lockstep, out=_out_dir(out, create=False),
                      system=system, echo=lambda s: err_console.print(s, markup=False), max_late=max_late,
                      signing_key=read_signing_key(signing_key))
    console.print(f"{rep.ticks} control periods ({rep.reason}); latest tick {rep.max_late_s * 1e3:.1f} ms late, "
                  f"{rep.missed} later than a period, {rep.timeouts} with stale telemetry (neutral); ignored "
                  f"{rep.ignored_messages} messages not from the vehicle and {rep.ignored_datagrams} datagrams from "
                  f"other addresses")
    console.print(f"wrote {', '.join(str(f) for f in rep.files)}")


@app.command("mavlink-sim")
def mavlink_sim_cmd(
    scenario: Annotated[str, typer.Argument(help="scenario file or built-in id whose vehicle is simulated")],
    connect: Annotated[str, typer.Option(
        "--connect", help="where the controller listens: udpout:HOST:PORT, or udpin:HOST:PORT / tcpin:HOST:PORT to "
                          "wait for it")] = "udpout:127.0.0.1:14550",
    lockstep: Annotated[bool, typer.Option("--lockstep", help="step the plant once per command received instead "
                                           "of in real time")] = False,
    odometry: Annotated[bool, typer.Option("--odometry/--no-odometry", help="send ODOMETRY besides ATTITUDE and "
                                           "LOCAL_POSITION_NED (ArduSub itself sends only those two)")] = True,
    system: Annotated[int, typer.Option("--system", min=1, max=255, help="this vehicle's MAVLink system id")] = 1,
    channels: Annotated[str | None, typer.Option("--channels", help="RC channel of each thruster, as given to "
                                                 "mavlink-control (default 1,2,...)")] = None,
    idle_timeout: Annotated[float, typer.Option("--idle-timeout", help="end when nothing arrives for this long "
                                                "after arming (s)")] = 30.0,
    gcs_system: Annotated[int, typer.Option("--gcs-system", min=1, max=255, help="the ground station's MAVLink "
                                            "system id: commands and RC overrides from any other are ignored")] = 255,
    max_late: Annotated[float, typer.Option("--max-late", min=0.0, max=1.0, help="warn when more than this fraction "
                                            "of the steps hold a command one period old")] = 0.05,
    signing_key: Annotated[Path | None, typer.Option("--signing-key", parser=_path, help="MAVLink 2 signing, as for "
                                                     "mavlink-control (the same key on both ends)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override a field: key=value")] = None,
    out: Annotated[Path, typer.Option("--out", parser=_path, help="output directory (mavlink-sim.parquet)")] = Path(
        "marinesmc-mavlink-sim"),
) -> None:
    """Expose a scenario's simulated vehicle (its waves, sensors and thrusters) as a MAVLink vehicle that
    sends HEARTBEAT, ATTITUDE, LOCAL_POSITION_NED and ODOMETRY and obeys arming, mode, RC_CHANNELS_OVERRIDE
    and MANUAL_CONTROL, until it is disarmed or the scenario ends; write the run as DIR/mavlink-sim.parquet."""
    from marinesmc.bridges.mavlink import read_signing_key, run_sim
    from marinesmc.scenario.load import parse_set

    out = _out_dir(out, create=False)  # created when the run is written
    res = run_sim(scenario, connect, overrides=parse_set(set_ or []) or None, lockstep=lockstep, odometry=odometry,
                  out=out, system=system, idle_timeout=idle_timeout, channels=channels, gcs_system=gcs_system,
                  max_late=max_late, signing_key=read_signing_key(signing_key),
                  echo=lambda s: err_console.print(s, markup=False))
    steps = int(res.provenance["mavlink"]["steps"])
    console.print(f"{steps} control periods simulated" + (f"; wrote {out / 'mavlink-sim.parquet'}" if steps else
                                                          " (never armed: nothing written)"))


@app.command("version")
def version_cmd() -> None:
    """Print the package version."""
    console.print(__version__)


class Terminated(BaseException):
    """SIGTERM arrived (exit code 143)."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point; maps errors to exit codes without tracebacks: 0 success, 1 numerical
    failure, 2 bad input, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM). Worker processes end
    with it; files are written whole or not at all."""
    import signal
    import threading

    old = None
    mem = os.environ.get("MARINESMC_MAX_MEMORY_GIB")  # --max-memory holds for this command only
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    from marinesmc._io import track_inputs

    track_inputs(True)  # an output of this command never replaces a file it read
    try:
        rc = app(args=argv, standalone_mode=False)
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False)
        return 130
    except Terminated:
        err_console.print("error: terminated", markup=False)
        return 143
    except ScenarioError as exc:
        err_console.print(f"error: {exc}", markup=False)
        return 2
    except NumericalError as exc:
        err_console.print(f"error: {exc}", markup=False)
        return 1
    except (LinkError, FloatingPointError, SearchError) as exc:  # a vehicle link failed; a controller's input
        # not finite; a search with no finite trial
        err_console.print(f"error: {exc}", markup=False)
        return 1
    except _ClickException as exc:
        msg = exc.format_message().replace("\n", " ")
        err_console.print(f"error: {msg}", markup=False)
        return int(getattr(exc, "exit_code", 2) or 2)
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        err_console.print("error: interrupted", markup=False)
        return 130
    finally:
        track_inputs(False)
        if old is not None:
            signal.signal(signal.SIGTERM, old)
        if mem is None:
            os.environ.pop("MARINESMC_MAX_MEMORY_GIB", None)
        else:
            os.environ["MARINESMC_MAX_MEMORY_GIB"] = mem
    if rc == 130:  # typer turns Ctrl-C inside a command into exit code 130
        err_console.print("error: interrupted", markup=False)
    return rc if isinstance(rc, int) else 0


if __name__ == "__main__":
    sys.exit(main())
