"""Claims of the papers and how they are decided: an :class:`Index` of metric records that a paper's
``claims()`` reads, :func:`decide` that turns one check into a :class:`Claim` with its verdict, the values it
read and its robustness over the sensitivity studies, and the helpers :func:`fmt` and :func:`total`."""

from dataclasses import dataclass, field
from typing import Any


@dataclass
class Claim:
    """One claim of a paper (``paper``, ``text``) as decided from the metric records: ``holds`` (None where
    undecided), the ``evidence`` sentence, the values read, the ``verdict`` and its robustness."""

    paper: str
    text: str
    holds: bool | None  # None: the scenarios that decide it were not run, or a value it needs is missing
    evidence: str
    #: the metric values the decision read: (scenario, metric, channel, value), in reading order
    numbers: list[tuple[str, str, str, float | None]] = field(default_factory=list)
    #: "holds", "does not hold", "not run" (its scenarios are missing) or "undecided" (a value is missing)
    verdict: str = ""
    #: "robust", "fragile" or "single run": the verdict re-decided on every shipped study that runs the
    #: same variants under another condition (Monte Carlo draws included); ``robustness_detail`` says where
    robustness: str = "single run"
    robustness_detail: str = ""

    def __post_init__(self) -> None:
        if not self.verdict:
            self.verdict = "not run" if self.holds is None else "holds" if self.holds else "does not hold"


class Index:
    """Metric records by (scenario, metric, channel) for the claims to read; while :func:`decide` runs a
    check it records every value read, and ``remap`` redirects scenario names to a sensitivity study's."""

    def __init__(self, records: list[dict[str, Any]]):
        self.v = {(r["scenario"], r["metric"], r["channel"]): r["value"] for r in records}
        self.records = records
        self.used: list[tuple[str, str, str, float | None]] | None = None  # reads, while a claim decides
        #: scenario name -> the name read instead (a claim re-decided on a sensitivity study's runs)
        self.remap: dict[str, str] = {}
        self.names = {s for (s, _, _) in self.v}
        #: study -> the study whose claims it re-tests (None: the built-in studies' declarations)
        self.sensitivity: dict[str, str] | None = None
        self._channels: dict[tuple[str, str], dict[str, float | None]] | None = None  # built on first all()

    def get(self, scenario: str, metric: str, channel: str) -> float | None:
        """The value of one metric record (in the record's unit), None if missing or undefined; recorded as read."""
        scenario = self.remap.get(scenario, scenario)
        v = self.v.get((scenario, metric, channel))
        if self.used is not None:
            self.used.append((scenario, metric, channel, v))
        return v

    def all(self, scenario: str, metric: str) -> dict[str, float | None]:
        """A metric's values of one scenario by channel (empty if it has none); every one recorded as read."""
        scenario = self.remap.get(scenario, scenario)
        if self._channels is None:  # (scenario, metric) -> {channel: value}, in record order
            self._channels = {}
            for (s, m, c), v in self.v.items():
                self._channels.setdefault((s, m), {})[c] = v
        out = dict(self._channels.get((scenario, metric), {}))
        if self.used is not None:
            self.used.extend((scenario, metric, c, v) for c, v in out.items())
        return out

    def value(self, scenario: str, metric: str, channel: str) -> float | None:
        """One value; channel "sum": the metric added over every channel it has (None if any is missing)."""
        if channel != "sum":
            return self.get(scenario, metric, channel)
        d = self.all(scenario, metric)
        return total(d) if d and all(v is not None for v in d.values()) else None

    def has(self, *scenarios: str) -> bool:
        """Whether every one of ``scenarios`` (after ``remap``) has records, i.e. was run."""
        return all(self.remap.get(s, s) in self.names for s in scenarios)


def fmt(v: Any) -> str:
    """A value for an evidence sentence: 3 significant digits (exponent form below 1e-3 or from 1e4 on), "—"
    for None, anything not a number as str."""
    if v is None:
        return "—"
    if isinstance(v, bool) or not isinstance(v, int | float):
        return str(v)
    if v == 0:
        return "0"
    a = abs(v)
    return f"{v:.3g}" if 1e-3 <= a < 1e4 else f"{v:.2e}"


def decide(paper: str, text: str, idx: Index, need: list[str], rule) -> Claim:
    """Decide one claim: "not run" unless every scenario in ``need`` has records; else call ``rule()``, which
    reads ``idx`` and returns (holds, evidence sentence). A missing value read (or an error from one) makes it
    "undecided"; a decided claim is re-decided on the sensitivity studies for its robustness."""
    if not idx.has(*need):
        return Claim(paper, text, None, "not run (scenarios missing: " + ", ".join(n for n in need
                                                                               if not idx.has(n)) + ")")
    idx.used = []
    try:
        holds, ev = rule()
        used = idx.used
    except (TypeError, KeyError, ValueError, ZeroDivisionError) as exc:  # a value missing or damaged
        used = idx.used
        gone = sorted({f"{s} {m}.{c}" for s, m, c, v in used if v is None})
        why = f"no value for {', '.join(gone)}" if gone else str(exc)
        return Claim(paper, text, None, f"undecided: {why}", used, "undecided")
    finally:
        idx.used = None
    if any(v is None for *_, v in used):  # decided around a missing value: say so, never a verdict
        gone = sorted({f"{s} {m}.{c}" for s, m, c, v in used if v is None})
        return Claim(paper, text, None, f"undecided: no value for {', '.join(gone)}", used, "undecided")
    claim = Claim(paper, text, bool(holds), ev, used)
    _robustness(claim, idx, need, rule)
    return claim


def sensitivity_studies() -> dict[str, str]:
    """Built-in study -> the study whose claims it re-tests (its ``sensitivity_of``)."""
    from marinesmc.scenario.ids import builtin_studies, study_info

    out = {}
    for st in builtin_studies():
        of = study_info(st).sensitivity_of
        if of:
            out[st] = of
    return out


def _alternatives(idx: Index, need: list[str], sensitivity: dict[str, str]) -> dict[str, list[dict[str, str]]]:
    """The sensitivity studies of the study a claim reads (all its scenarios from one study) that ran its
    variants: study -> name maps, one per condition (variant ``<v>`` itself, or ``<v>-<condition>`` for
    each condition all the variants have, Monte Carlo draws ``-mcNN`` included)."""
    studies = {n.split(".", 1)[0] for n in need}
    if len(studies) != 1 or not all("." in n for n in need):
        return {}
    own = studies.pop()
    variants = [n.split(".", 1)[1] for n in need]
    by_study: dict[str, set[str]] = {}
    for name in idx.names:
        if "." in name:
            st, var = name.split(".", 1)
            if sensitivity.get(st) == own:
                by_study.setdefault(st, set()).add(var)
    out: dict[str, list[dict[str, str]]] = {}
    for st, vs in sorted(by_study.items()):
        if all(v in vs for v in variants):
            out[st] = [{n: f"{st}.{v}" for n, v in zip(need, variants, strict=True)}]
            continue
        conds = sorted({x[len(v) + 1:] for x in vs for v in variants if x.startswith(v + "-")})
        maps = [{n: f"{st}.{v}-{c}" for n, v in zip(need, variants, strict=True)} for c in conds
                if all(f"{v}-{c}" in vs for v in variants)]
        if maps:
            out[st] = maps
    return out


def _robustness(claim: Claim, idx: Index, need: list[str], decide) -> None:
    """Re-decide a decided claim on every condition of its sensitivity studies; robust if the verdict never
    flips there, fragile (naming the study) if it does, single run without any."""
    if idx.sensitivity is None:
        idx.sensitivity = sensitivity_studies()
    alts = _alternatives(idx, need, idx.sensitivity)
    if not alts:
        return
    parts, flips = [], []
    for st, maps in alts.items():
        same = 0
        for m in maps:
            idx.remap = m
            try:
                h, _ = decide()
                same += bool(h) == claim.holds
            except (TypeError, KeyError, ValueError, ZeroDivisionError):
                pass  # a value missing there: it neither confirms nor flips
            finally:
                idx.remap = {}
        parts.append(f"{st}: holds" if claim.holds and len(maps) == 1 and same else
                     f"{st}: {'the same verdict' if same == len(maps) else 'flips'}" if len(maps) == 1 else
                     f"{st}: {'holds' if claim.holds else 'the same verdict'} in {same} of {len(maps)} "
                     f"{'draws' if all('-mc' in next(iter(m.values())) for m in maps) else 'conditions'}")
        if same < len(maps):
            flips.append(st)
    claim.robustness = "fragile" if flips else "robust"
    claim.robustness_detail = ("flipped by " + ", ".join(flips) + "; " if flips else "") + \
        "re-decided on " + "; ".join(parts)


def total(d: dict[str, float | None]) -> float:
    """The sum of the values of ``d`` (e.g. a metric over its channels from :meth:`Index.all`), None ones skipped."""
    return float(sum(v for v in d.values() if v is not None))
