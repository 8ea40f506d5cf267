"""Many runs at once: a list of scenarios (a study, a Monte Carlo study, a sweep built in Python)
simulated in a process pool, returning metric records in input order.

Each scenario is plain, picklable data and :func:`~marinesmc.sim.build.simulate` is a pure function
of it (seeded randomness only), so a run gives bit-identical results in a worker and in the
calling process. A numerical failure of one run does not stop the others: it becomes a
``failed_at`` record (metric ``failed_at``, channel ``t``, value = the time of failure in s) and an
entry of ``failures``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from marinesmc._pool import default_jobs
from marinesmc.errors import NumericalError
from marinesmc.scenario.load import Scenario, load_scenario
from marinesmc.sim.result import Result


@dataclass
class Batch:
    """Outcome of :func:`run_many`: metric ``records`` of every run (input order), ``results`` (one
    list of Results per scenario, a fleet giving one per vessel; only with ``keep_results``) and
    ``failures`` (scenario name -> message of its numerical failure)."""

    records: list[dict[str, Any]]
    results: list[list[Result]] | None = None
    failures: dict[str, str] = field(default_factory=dict)


def _one(data: dict[str, Any], keep: bool) -> tuple[list[dict[str, Any]], list[Result] | None, str | None]:
    from marinesmc.analysis.metrics import compute_metrics, failure_record, fleet_metrics
    from marinesmc.sim.build import simulate, simulate_fleet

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
    from marinesmc.studies.executors import check_scheduler, executor

    check_scheduler(scheduler, "scheduler")
    scs = [s if isinstance(s, Scenario) else load_scenario(s) for s in scenarios]
    datas = [sc.to_dict() for sc in scs]
    jobs = jobs or default_jobs()
    if scheduler in (None, "processes") and (jobs <= 1 or len(datas) <= 1):
        outs = [_one(d, keep_results) for d in datas]
    else:
        from marinesmc.sim.warm import warm_up

        with executor(scheduler, min(jobs, max(1, len(datas)))) as pool:
            warm_up(max(2, pool.workers), scs, pool)  # compiled once, side by side, not in every worker at once
            outs = list(pool.map(_one, datas, [keep_results] * len(datas)))
    failures = {sc.name: msg for sc, (_, _, msg) in zip(scs, outs, strict=True) if msg is not None}
    return Batch(records=[r for recs, _, _ in outs for r in recs],
                 results=[res or [] for _, res, _ in outs] if keep_results else None, failures=failures)
