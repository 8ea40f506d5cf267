"""Many runs at once: a list of scenarios (a study, a Monte Carlo study, a sweep built in Python)
simulated in a process pool, returning metric records in input order.

Each scenario is plain, picklable data and :func:`~marinesmc.sim.runner.simulate` is a pure function
of it (seeded randomness only), so a run gives bit-identical results in a worker and in the
calling process. A numerical failure of one run does not stop the others: it becomes a
``failed_at`` record (metric ``failed_at``, channel ``t``, value = the time of failure in s) and an
entry of ``failures``.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from marinesmc._io import check_output, remove_stale_temporaries, write_text_atomic
from marinesmc._pool import default_jobs
from marinesmc._version import __version__
from marinesmc.errors import NumericalError, ScenarioError
from marinesmc.scenario.ids import load_scenario
from marinesmc.scenario.load import fleet_scenarios
from marinesmc.scenario.schema import Scenario
from marinesmc.sim.build import build
from marinesmc.sim.result import Result
from marinesmc.sim.warm import warm_up
from marinesmc.studies.comparisons import FIGURES, SCENARIOS_GROUP, base_variant, has_own_section, run_figure
from marinesmc.studies.executors import check_scheduler, executor


@dataclass
class Batch:
    """Outcome of :func:`run_many`: metric ``records`` of every run (input order), ``results`` (one
    list of Results per scenario, a fleet giving one per vessel; only with ``keep_results``) and
    ``failures`` (scenario name -> message of its numerical failure)."""

    records: list[dict[str, Any]]
    results: list[list[Result]] | None = None
    failures: dict[str, str] = field(default_factory=dict)


def run_records(data: dict[str, Any], keep: bool) -> tuple[list[dict[str, Any]], list[Result] | None, str | None]:
    """Simulate one scenario (plain data; a fleet gives one Result per vessel) and compute its metric records:
    (records, the Results if ``keep`` else None, None), or on a numerical failure ([the ``failed_at`` record],
    None, the failure's message)."""
    from marinesmc.analysis.metrics import compute_metrics, failure_record, fleet_metrics
    from marinesmc.sim.entry import simulate
    from marinesmc.sim.runner import simulate_fleet

    sc = load_scenario(data)
    try:
        results = simulate_fleet(sc) if sc.fleet is not None else [simulate(sc)]
    except NumericalError as exc:
        return [failure_record(sc, exc.t)], None, str(exc)
    records = [r for res in results for r in compute_metrics(res)]
    if sc.fleet is not None:
        records.extend(fleet_metrics(results))
    return records, (results if keep else None), None


def run_many(scenarios: Iterable[Scenario | str | Path | dict[str, Any]], jobs: int = 0,
             keep_results: bool = False, scheduler: Any = None) -> Batch:
    """Simulate every scenario (built-in id, file, plain data or Scenario) in ``jobs`` processes
    (0: one per usable core, the CPU affinity's, at most 8; 1: in this process), or on ``scheduler``
    (``"local:N"``, a Dask scheduler's address or a ``distributed.Client``: see :mod:`marinesmc.studies.executors`),
    and compute their metrics. The records are the same bits wherever the runs execute.

    All scenarios are validated before any runs, so bad input fails fast with a
    :class:`~marinesmc.errors.ScenarioError`. Pass the records to :func:`~marinesmc.analysis.metrics.summarize`
    for Monte Carlo statistics."""
    check_scheduler(scheduler, "scheduler")
    scs = [s if isinstance(s, Scenario) else load_scenario(s) for s in scenarios]
    datas = [sc.to_dict() for sc in scs]
    jobs = jobs or default_jobs()
    outs = _dispatch(run_records, len(datas), lambda i: (datas[i], keep_results),
                     jobs=min(jobs, max(1, len(datas))), scheduler=scheduler, warm=lambda: scs)
    failures = {sc.name: msg for sc, (_, _, msg) in zip(scs, outs, strict=True) if msg is not None}
    return Batch(records=[r for recs, _, _ in outs for r in recs],
                 results=[res or [] for _, res, _ in outs] if keep_results else None, failures=failures)


@contextlib.contextmanager
def open_pool(jobs: int, scheduler: Any, scenarios: list[Scenario] | None) -> Iterator[Any]:
    """An executor of ``jobs`` workers (see :mod:`marinesmc.studies.executors`), its workers warmed up with the
    kernels of ``scenarios`` (None: no warm-up, nothing will run), kept open across several batches of runs
    (the trials of a tuning); None where the runs go in this process (the local default scheduler and one
    job). Pass it to :func:`records_of`."""
    if scheduler in (None, "processes") and jobs <= 1:
        yield None
        return
    with executor(scheduler, jobs) as pool:
        if scenarios is not None:  # compiled once, side by side, in the workers, which keep it
            warm_up(max(2, pool.workers), scenarios, pool)
        yield pool


def records_of(datas: list[dict[str, Any]], pool: Any = None) -> list[tuple]:
    """:func:`run_records` of every scenario (plain data), in input order, in ``pool`` (from :func:`open_pool`)
    or in this process."""
    if pool is None:
        return [run_records(d, False) for d in datas]
    return list(pool.map(run_records, datas, [False] * len(datas)))


def safe_name(name: str) -> str:
    """A run's name as a file name: letters, digits and - _ . kept, everything else _."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


#: what describes a whole output directory: removed before a run writes into it, rewritten at the end
REPORT_FILES = ("metrics.json", "index.html", "claims.json", "summary.json")


def clear_reports(out: Path) -> None:
    """Remove the reports of an earlier run in ``out``, so that an interrupted run leaves none that
    describes runs it did not rewrite."""
    for name in REPORT_FILES:
        try:
            (out / name).unlink(missing_ok=True)
        except OSError as exc:
            raise ScenarioError("--out", f"cannot replace {out / name}: {exc.strerror or exc}") from None


def earlier_runs(out: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The records and run infos of ``out/metrics.json`` (empty where there is none), for a command that adds
    its runs to those already in the directory (``marinesmc run``). A file there that is not a metrics file is
    a ScenarioError: it is not replaced."""
    path = Path(out) / "metrics.json"
    if not path.exists():
        return [], []
    from marinesmc._io import MAX_FILE_BYTES, read_limited

    try:
        doc = json.loads(read_limited(path, "--out", 64 * MAX_FILE_BYTES, note=False))  # merged into, in place
    except (ValueError, RecursionError):
        doc = None
    if not isinstance(doc, dict) or not isinstance(doc.get("records"), list) or not isinstance(
            doc.get("runs", []), list) or not all(isinstance(r, dict) and isinstance(r.get("scenario"), str)
                                                  for r in [*doc["records"], *doc.get("runs", [])]):
        raise ScenarioError("--out", f"{path} is not a marinesmc metrics file; the runs of this command would "
                                     "replace it: remove it or choose another --out")
    return doc["records"], doc.get("runs", [])


def merge_runs(old: tuple[list[dict[str, Any]], list[dict[str, Any]]], records: list[dict[str, Any]],
               runs: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The earlier records and runs (:func:`earlier_runs`) with those of the same run names replaced by the new
    ``records`` and ``runs``, the others kept, in their order, the new ones last."""
    names = {r["scenario"] for r in runs} | {r["scenario"] for r in records}
    names |= {r["fleet"] for r in runs if r.get("fleet")}
    keep = [r for r in old[0] if r["scenario"] not in names]
    kept_runs = [r for r in old[1] if r["scenario"] not in names and r.get("fleet") not in names]
    return keep + records, kept_runs + runs


#: the folder of an output directory that holds one file per finished run (for --resume)
DONE_DIR = ".done"


def run_key(sc, series: bool) -> str:
    """What makes a finished run reusable: the SHA-256 of its resolved scenario, the package version, the
    contents of its plugin files and whether its time series is stored."""
    import hashlib

    from marinesmc.blocks import file_sha256

    doc = {"scenario": sc.to_dict(), "version": __version__, "series": bool(series),
           "plugins": [file_sha256(p) for p in sc.plugins]}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, allow_nan=False).encode()).hexdigest()


def _finished(out: Path, name: str, key: str, series: bool) -> tuple[list[dict], list[dict]] | None:
    """The records and run infos of a run that a previous command finished with the same key (None: run it)."""
    path = out / DONE_DIR / f"{safe_name(name)}.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("key") != key:
        return None
    runs = doc.get("runs")
    if not isinstance(runs, list) or not isinstance(doc.get("records"), list):
        return None
    if series and any(r.get("file") and not (out / r["file"]).is_file() for r in runs):
        return None  # its time series is gone: run it again
    return doc["records"], runs


def run_to_dir(scenario: dict, out: str, record_failure: bool = False, series: bool = True, key: str | None = None
             ) -> tuple[list[dict], list[dict]]:
    """Simulate one scenario (every vessel of a fleet), write its Parquet file(s) (unless not
    ``series``) and resolved scenario, return (records, run infos). With ``record_failure`` a
    numerical failure becomes a ``failed_at`` record (the time, s) and a run info with the message
    instead of an exception. With ``key`` (see :func:`run_key`) the run's records and infos go to
    ``out/.done/<name>.json`` last, atomically: a run found there is finished (``--resume``).

    Top level so that a process pool can run it; the scenario travels as plain data."""
    if key is not None:  # an older finished run of this name no longer describes what is written now
        (Path(out) / DONE_DIR / f"{safe_name(scenario['name'])}.json").unlink(missing_ok=True)
    records, infos = _simulate_one(scenario, out, record_failure, series)
    if key is not None:
        write_text_atomic(Path(out) / DONE_DIR / f"{safe_name(scenario['name'])}.json",
                          json.dumps({"key": key, "records": records, "runs": infos}, allow_nan=False))
    return records, infos


def _python_cost(p: dict[str, Any]) -> dict[str, Any]:
    """What a run of a Python controller cost per control step: its own code's wall time (s) and the loop's around
    it (s), with the class and the steps."""
    steps = max(int(p["steps"]), 1)
    return {"object": p["object"], "steps": p["steps"], "step_s": p["user_time_s"] / steps,
            "loop_s": p["loop_overhead_per_step_s"]}


def _simulate_one(scenario: dict, out: str, record_failure: bool, series: bool) -> tuple[list[dict], list[dict]]:
    from marinesmc.analysis.metrics import compute_metrics, failure_record, fleet_metrics
    from marinesmc.sim.runner import run_built, simulate_fleet

    sc = load_scenario(scenario)
    t0 = time.perf_counter()
    try:
        if sc.fleet is not None:
            results = simulate_fleet(sc)
        elif sc.controller.kind == "python":  # a Python class, stepped through the Plant
            from marinesmc.sim.pyloop import run_python

            results = [run_python(sc)]
        else:
            b = build(sc)
            results = [run_built(b, chunks=int(min(100, max(1, b.n_steps * b.n_sub // 100_000))))]
    except NumericalError as exc:
        if not record_failure:
            raise
        rec = failure_record(sc, exc.t)
        info = {"scenario": sc.name, "study": sc.study, "base_variant": _variant_of(sc), "file": None,
                "wall_time_s": time.perf_counter() - t0,
                "description": sc.description, "paper": sc.paper, "failed": str(exc),
                "expected_failure": bool(sc.options.get("expected_failure", False)),
                **({"sweep": sc.options["sweep"]} if "sweep" in sc.options else {})}
        _write_scenario(Path(out), sc)  # a failed run's scenario and options are shown like any other's
        return [rec], [info]
    wall = time.perf_counter() - t0
    outp = Path(out)
    records: list[dict] = []
    infos = []
    every = sc.output.stored_every(sc.timing)
    for res in results:
        rsc = res.provenance["scenario"]
        res.provenance["wall_time_s"] = wall / len(results)
        records.extend(compute_metrics(res))  # from the full log, before any storage decimation
        path = res.decimated(every).to_parquet(outp / f"{safe_name(rsc['name'])}.parquet") \
            if series else None
        infos.append({"scenario": rsc["name"], "study": sc.study, "base_variant": _variant_of(sc),
                      "file": path.name if path else None,
                      "wall_time_s": wall / len(results), "description": sc.description, "paper": sc.paper,
                      "stored_every": every, "fleet": sc.name if sc.fleet is not None else None,
                      "controller_option": sc.options.get("controller") if sc.options.get("preset") else None,
                      **({"sweep": sc.options["sweep"]} if "sweep" in sc.options else {}),
                      **({"python_controller": _python_cost(res.provenance["python_controller"])}
                         if "python_controller" in res.provenance else {})})
    if sc.fleet is not None:
        records.extend(fleet_metrics(results))
    _write_scenario(outp, sc)
    return records, infos


def _variant_of(sc: Scenario) -> str | None:
    """The study variant of a run without its sweep point and draw (None outside a study)."""
    return base_variant({"study": sc.study, "name": sc.name, "options": sc.options}) if sc.study else None


def _write_scenario(out: Path, sc: Scenario) -> None:
    """``out/<name>.scenario.json``: the resolved scenario of a run (every option and ambiguity choice)."""
    write_text_atomic(out / f"{safe_name(sc.name)}.scenario.json", json.dumps(sc.to_dict(), indent=1))


class Progress(Protocol):
    """What the engine tells about a study's progress (the CLI draws a bar; None: nothing is told)."""

    def start(self, total: int, done: int) -> None:
        """``total`` runs, of which ``done`` were finished before (resumed)."""

    def running(self, name: str) -> None:
        """The run ``name`` starts in this process."""

    def finished(self, name: str) -> None:
        """The run ``name`` has finished (its files are written)."""


def _dispatch(fn: Callable[..., Any], n: int, payload: Callable[[int], tuple], *, jobs: int, scheduler: Any,
              warm: Callable[[], list], cost: list[float] | None = None,
              on_done: Callable[[int, Any, Any], None] | None = None,
              at_start: Callable[[Any], list] | None = None, at_end: Callable[[Any, list], None] | None = None,
              name: Callable[[int], str] | None = None, progress: Progress | None = None) -> list[Any]:
    """Run ``fn(*payload(i))`` for i < n and return the outputs in input order: in this process where
    ``scheduler`` is the local default and one job (or one run) is asked for, else on an executor of ``jobs``
    workers (see :mod:`marinesmc.studies.executors`). There the kernels of ``warm()``'s scenarios are compiled
    first, side by side; the most costly runs (``cost``) go first, a few in flight at a time, so that
    ``on_done(i, output, pool)`` can submit work of its own (a paper's figures) as soon as its runs are in.
    ``at_start(pool)`` gives futures to submit before the runs, ``at_end(pool, futures)`` collects them."""
    out: list[Any] = [None] * n
    if scheduler in (None, "processes") and (jobs <= 1 or n <= 1):
        for i in range(n):
            if progress is not None and name is not None:
                progress.running(name(i))
            out[i] = fn(*payload(i))
            if on_done is not None:
                on_done(i, out[i], None)
        if at_end is not None:
            at_end(None, [])
        return out
    with open_pool(jobs, scheduler, warm() if n else None) as pool:
        n_workers = pool.workers
        order = sorted(range(n), key=lambda i: -cost[i]) if cost is not None else list(range(n))
        extra = at_start(pool) if at_start is not None else []
        nxt = 0
        futs: dict = {}
        while nxt < len(order) or futs:
            while nxt < len(order) and len(futs) < n_workers + 1:
                i = order[nxt]
                futs[pool.submit(fn, *payload(i))] = i
                nxt += 1
            for f in pool.wait_first(list(futs)):
                i = futs.pop(f)
                out[i] = f.result()
                if on_done is not None:
                    r = on_done(i, out[i], pool)
                    if r is not None:
                        extra.append(r)
        if at_end is not None:
            at_end(pool, extra)
    return out


def run_study(scenarios: list[Scenario], out: Path, jobs: int = 1, record_failures: bool = False,
              figures: bool = False, series: bool = True, scheduler: Any = None, resume: bool = False,
              consume: bool = False, progress: Progress | None = None
              ) -> tuple[list[dict], list[dict], list[Path]]:
    """Simulate validated scenarios into the output directory ``out`` (in ``jobs`` processes, or on
    ``scheduler``: see :mod:`marinesmc.studies.executors`) and return (metric records in scenario order, run
    infos, figure files). Each finished run writes its Parquet file(s) and resolved scenario as it completes
    (:func:`run_to_dir`); with ``resume`` a run that an earlier call finished with the same key
    (:func:`run_key`) is not run again. With ``record_failures`` a numerical failure becomes a ``failed_at``
    record instead of an exception. With ``consume`` the list is emptied and each scenario dropped once it
    is handed to a worker, so that a large study does not hold every scenario until the end.

    Every scenario is built before anything runs (bad input fails first), and the reports of an earlier run
    in ``out`` are removed (:func:`clear_reports`). With ``figures`` each paper's figures (or those of a study
    beyond the papers) are drawn, in the same pool, as soon as the last of its runs has finished."""
    check_scheduler(scheduler)
    out = Path(out).resolve()  # workers (Dask ones elsewhere included) write here, whatever their directory
    seen: dict[str, str] = {}
    for sc in scenarios:  # one file name per run: two names that write the same file are refused
        f = safe_name(sc.name)
        if f in seen and seen[f] != sc.name:
            raise ScenarioError("name", f"runs {seen[f]!r} and {sc.name!r} would write the same files ({f}.*)")
        seen[f] = sc.name

    papers: dict[str, list[str]] = {}  # paper -> names of its runs (fleet vessels expanded)
    cost: list[float] = []  # plant steps: the longest runs go to the pool first, so no long one is last
    for sc in scenarios:  # validate and build everything before running anything
        vessels = fleet_scenarios(sc)
        steps = 0.0
        for name in dict.fromkeys([sc.name] + [vs.name for vs in vessels]):  # its files may be written there
            for suffix in (".scenario.json", ".parquet"):
                check_output(Path(out) / f"{safe_name(name)}{suffix}")
        for vs in vessels:
            if vs.controller.kind == "python":  # stepped through the Plant: its class and options checked
                from marinesmc.sim.pyloop import validate_python

                steps += validate_python(vs) * 4.0  # the Python loop costs more per step than a compiled one
                continue
            b = build(vs)
            steps += float(b.n_steps) * b.n_sub * (1.0 + len(b.internal_names) / 20.0)
        cost.append(steps)
        group = sc.paper or (sc.study if sc.study in FIGURES else None)  # whose figures it is in
        if figures and group:
            papers.setdefault(group, []).extend(vs.name for vs in vessels)
    shown: set[tuple[str, str]] = set()
    typical: set[str] = set()  # the run drawn for each variant of a study with no section of its own
    for sc in scenarios:
        if figures and not sc.paper and not has_own_section(sc.study) and sc.fleet is None:
            key = (sc.study or SCENARIOS_GROUP, _variant_of(sc) or sc.name)
            if key not in shown:
                shown.add(key)
                typical.add(sc.name)
    for name in ("metrics.json", "index.html", "claims.json", "summary.json"):
        check_output(Path(out) / name)
    clear_reports(out)  # everything validated: from here on the old reports would describe stale runs
    if consume:  # this function holds the only list from here on
        given, scenarios = scenarios, list(scenarios)
        given.clear()
    groups = [sc.paper or sc.study for sc in scenarios]
    names = [sc.name for sc in scenarios]
    n_all = len(scenarios)
    keys = [run_key(sc, series) for sc in scenarios]
    results: list[tuple[list[dict], list[dict]] | None] = [None] * n_all
    if resume:
        remove_stale_temporaries(out / DONE_DIR)  # what a killed command was writing there
        for i, sc in enumerate(scenarios):
            results[i] = _finished(out, sc.name, keys[i], series)
    todo = [i for i in range(n_all) if results[i] is None]
    left = {p: sum(1 for i in todo if groups[i] == p) for p in papers}
    figs: list[Path] = []
    if progress is not None:
        progress.start(n_all, n_all - len(todo))

    def payload(j: int) -> tuple:
        i = todo[j]
        args = (scenarios[i].to_dict(), str(out), record_failures, series, keys[i])
        if consume:  # the submitted task holds its own copy
            scenarios[i] = None
        return args

    def on_done(j: int, res: Any, pool: Any) -> Any:
        i = todo[j]
        results[i] = res
        if progress is not None:
            progress.finished(names[i])
        if names[i] in typical and not res[1][0].get("failed"):  # its time-series figure, for the report
            args = (str(out / res[1][0]["file"]), str(out / "figures"))
            if pool is None:
                figs.append(run_figure(*args))
            else:
                return pool.submit(_figure_files, *args)
        p = groups[i]
        if pool is not None and p in left and left[p] > 0:
            left[p] -= 1
            if left[p] == 0:
                return pool.submit(figures_of, p, papers[p], str(out))
        return None

    def at_start(pool: Any) -> list:
        return [pool.submit(figures_of, p, papers[p], str(out)) for p in papers if left.get(p) == 0]

    def at_end(pool: Any, futs: list) -> None:
        if pool is None:
            for p, ns in papers.items():
                figs.extend(Path(f) for f in figures_of(p, ns, str(out)))
        for f in futs:
            figs.extend(Path(x) for x in f.result())

    _dispatch(run_to_dir, len(todo), payload, jobs=jobs, scheduler=scheduler,
              warm=lambda: [scenarios[i] for i in todo], cost=[cost[i] for i in todo], on_done=on_done,
              at_start=at_start, at_end=at_end, name=lambda j: names[todo[j]], progress=progress)
    records = [r for res in results for r in res[0]]
    runs = [info for res in results for info in res[1]]
    return records, runs, figs


def _figure_files(result_path: str, outdir: str) -> list[str]:
    """:func:`~marinesmc.studies.comparisons.run_figure` as a list of file names (top level: runs in a worker)."""
    return [str(run_figure(result_path, outdir))]


def figures_of(paper: str, names: list[str], out: str) -> list[str]:
    """One paper's figures, or those of a study beyond the papers (marinesmc.studies.comparisons), from the Parquet
    results just written (top level: runs in a worker)."""
    from collections.abc import Mapping

    from marinesmc.sim.result import read_result
    from marinesmc.studies.papers import paper_module

    draw = FIGURES.get(paper)
    if draw is None:
        mod = paper_module(paper)
        if mod is None or not hasattr(mod, "figures"):
            return []
        draw = mod.figures
    outp = Path(out)

    class _Lazy(Mapping):
        """Results by scenario name, each read from its Parquet file when a figure asks for it."""

        def __init__(self) -> None:
            self.paths = {n: outp / f"{safe_name(n)}.parquet" for n in names}
            self.paths = {n: p for n, p in self.paths.items() if p.exists()}
            self.cache: dict = {}

        def __getitem__(self, name):
            if name not in self.cache:
                self.cache[name] = read_result(self.paths[name])
            return self.cache[name]

        def __iter__(self):
            return iter(self.paths)

        def __len__(self) -> int:
            return len(self.paths)

        def __contains__(self, name) -> bool:
            return name in self.paths

    return [str(p) for p in draw(_Lazy(), outp / "figures")]
