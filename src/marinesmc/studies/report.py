"""The reproduction report: one offline HTML page (``DIR/index.html``) built from saved results.

Inputs, all written by ``marinesmc reproduce`` into DIR: ``metrics.json`` (metric records and run
metadata), ``<scenario>.scenario.json`` (the resolved scenarios, with every option and ambiguity
choice) and ``figures/*.png``. Nothing is simulated here, so ``marinesmc report DIR`` rebuilds
the page in about a second. The page has no scripts or styles from outside (it works from
file://); a small inline script only marks, for the browser test, whether every image loaded.

Sections: a summary table of every claim of every paper (holds / does not hold / not run, with the
numbers that decide it), then per paper its claims, a table of our values beside the published
ones with the ratio, the figures, the assumptions and options of the runs (each ambiguity with
its number A-n in the paper's spec) and the run metadata (package version, date, machine, wall
time per scenario).
"""

from __future__ import annotations

import html
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from marinesmc.analysis.metrics import monte_carlo_group, summarize
from marinesmc.errors import ScenarioError

PAPERS = {
    "zhou2024": ("Zhou & Mu 2024", "6-DOF ROV: fast sliding-mode control with a fixed-time disturbance observer",
                 "zhou2024_fsmc_fdo.md"),
    "liu2019": ("Liu et al. 2019", "Hydrofoil craft: modified adaptive complementary SMC with a nonlinear "
                "disturbance observer", "liu2019_macsmc_ndob_hydrofoil.md"),
    "tan2025": ("Tan, Liu & Zhou 2025", "Cybership II: fractional-order terminal SMC, lumped disturbance "
                "observer, potential-field avoidance", "tan2025_afonftsmc_nldo_usv.md"),
    "tugal2022": ("Tugal et al. 2022", "BlueROV2 Heavy: SMC with time-delay estimation vs PID",
                  "tugal2022_smc_tde_bluerov2.md"),
}


@dataclass
class Claim:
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


class _Index:
    def __init__(self, records: list[dict[str, Any]]):
        self.v = {(r["scenario"], r["metric"], r["channel"]): r["value"] for r in records}
        self.records = records
        self.used: list[tuple[str, str, str, float | None]] | None = None  # reads, while a claim decides
        #: scenario name -> the name read instead (a claim re-decided on a sensitivity study's runs)
        self.remap: dict[str, str] = {}
        self.names = {s for (s, _, _) in self.v}
        #: study -> the study whose claims it re-tests (None: the built-in studies' declarations)
        self.sensitivity: dict[str, str] | None = None

    def get(self, scenario: str, metric: str, channel: str) -> float | None:
        scenario = self.remap.get(scenario, scenario)
        v = self.v.get((scenario, metric, channel))
        if self.used is not None:
            self.used.append((scenario, metric, channel, v))
        return v

    def all(self, scenario: str, metric: str) -> dict[str, float | None]:
        scenario = self.remap.get(scenario, scenario)
        out = {c: v for (s, m, c), v in self.v.items() if s == scenario and m == metric}
        if self.used is not None:
            self.used.extend((scenario, metric, c, v) for c, v in out.items())
        return out

    def value(self, scenario: str, metric: str, channel: str) -> float | None:
        """One value; channel "sum": the metric added over every channel it has (None if any is missing)."""
        if channel != "sum":
            return self.get(scenario, metric, channel)
        d = self.all(scenario, metric)
        return _sum(d) if d and all(v is not None for v in d.values()) else None

    def has(self, *scenarios: str) -> bool:
        return all(self.remap.get(s, s) in self.names for s in scenarios)


def _f(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool) or not isinstance(v, int | float):
        return str(v)
    if v == 0:
        return "0"
    a = abs(v)
    return f"{v:.3g}" if 1e-3 <= a < 1e4 else f"{v:.2e}"


def _claim(paper: str, text: str, idx: _Index, need: list[str], decide) -> Claim:
    if not idx.has(*need):
        return Claim(paper, text, None, "not run (scenarios missing: " + ", ".join(n for n in need
                                                                               if not idx.has(n)) + ")")
    idx.used = []
    try:
        holds, ev = decide()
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
    _robustness(claim, idx, need, decide)
    return claim


def _sensitivity_studies() -> dict[str, str]:
    """Built-in study -> the study whose claims it re-tests (its ``sensitivity_of``)."""
    from marinesmc.scenario.load import study_info
    from marinesmc.scenario.ids import builtin_studies

    out = {}
    for st in builtin_studies():
        of = study_info(st).sensitivity_of
        if of:
            out[st] = of
    return out


def _alternatives(idx: _Index, need: list[str], sensitivity: dict[str, str]) -> dict[str, list[dict[str, str]]]:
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


def _robustness(claim: Claim, idx: _Index, need: list[str], decide) -> None:
    """Re-decide a decided claim on every condition of its sensitivity studies; robust if the verdict never
    flips there, fragile (naming the study) if it does, single run without any."""
    if idx.sensitivity is None:
        idx.sensitivity = _sensitivity_studies()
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


def _sum(d: dict[str, float | None]) -> float:
    return float(sum(v for v in d.values() if v is not None))


def claims(records: list[dict[str, Any]], sensitivity: dict[str, str] | None = None) -> list[Claim]:
    """Every paper's claims, decided from our metric records; each decided one also over its sensitivity
    studies (``sensitivity``: study -> the study it re-tests; default: the built-in declarations)."""
    ix = _Index(records)
    ix.sensitivity = sensitivity
    out: list[Claim] = []
    dofs6 = ("x", "y", "z", "phi", "theta", "psi")

    # ---- Zhou & Mu 2024
    f2, c2 = "zhou2024-case2.fsmc-fdo", "zhou2024-case2.csmc"

    def z1():
        worse = [d for d in dofs6 if not ix.get(f2, "ss_rmse", d) < ix.get(c2, "ss_rmse", d)]
        ev = ", ".join(f"{d}: {_f(ix.get(f2, 'ss_rmse', d))} vs {_f(ix.get(c2, 'ss_rmse', d))}" for d in dofs6)
        return not worse, f"RMS error 30–70 s, FSMC-FDO vs CSMC: {ev}"
    out.append(_claim("zhou2024", "FSMC-FDO tracks with lower error than CSMC under the case-2 disturbance "
                                  "(every DOF)", ix, [f2, c2], z1))

    def z2():
        parts, ok = [], True
        for c in (1, 2, 3):
            a, b = _sum(ix.all(f"zhou2024-case{c}.fsmc-fdo", "chattering")), _sum(
                ix.all(f"zhou2024-case{c}.csmc", "chattering"))
            ok &= a < b
            parts.append(f"case {c}: {_f(a)} vs {_f(b)}")
        return ok, "chattering index (sum over inputs, N/s), FSMC-FDO vs CSMC: " + "; ".join(parts)
    out.append(_claim("zhou2024", "FSMC-FDO chatters less than CSMC", ix,
                      [f"zhou2024-case{c}.{v}" for c in (1, 2, 3) for v in ("fsmc-fdo", "csmc")], z2))
    f3, c3 = "zhou2024-case3.fsmc-fdo", "zhou2024-case3.csmc"

    def z3():
        ok = all(ix.get(f3, "rmse", d) < ix.get(c3, "rmse", d) for d in ("x", "y"))
        ev = ", ".join(f"{d}: {_f(ix.get(f3, 'rmse', d))} vs {_f(ix.get(c3, 'rmse', d))} m" for d in ("x", "y"))
        return ok, f"case-3 RMSE FSMC-FDO vs CSMC: {ev} (Table 3: x 0.0022 vs 0.0066, y 0.0040 vs 0.0118)"
    out.append(_claim("zhou2024", "Case 3: FSMC-FDO has lower x and y RMSE than CSMC (Table 3)", ix, [f3, c3], z3))
    f1, c1 = "zhou2024-case1.fsmc-fdo", "zhou2024-case1.csmc"

    def z4():
        of = max(ix.all(f1, "overshoot").values(), default=0.0) or 0.0
        oc = max(ix.all(c1, "overshoot").values(), default=0.0) or 0.0
        return of > 1.0 and oc > 1.0, (f"largest step overshoot over the 6 DOF: FSMC-FDO {_f(of)} %, CSMC {_f(oc)} % "
                                       "(Table 2: several %; no candidate in zhou2024-overshoot reaches 2 %)")
    out.append(_claim("zhou2024", "Case 1: the step responses overshoot by a few percent (Table 2)", ix, [f1, c1], z4))

    # ---- Liu et al. 2019
    names = {c: f"liu2019-chi45.{c}-nominal" for c in ("macsmc-ndob", "csmc-ndob", "csmc")}

    def l1():
        z = {c: ix.get(s, "ss_rmse", "z") for c, s in names.items()}
        th = {c: ix.get(s, "ss_rmse", "theta") for c, s in names.items()}
        ok = z["macsmc-ndob"] < z["csmc-ndob"] < z["csmc"] and th["macsmc-ndob"] < th["csmc-ndob"] < th["csmc"]
        return ok, ("steady-state RMS heave (m) MACSMC-NDOB / CSMC-NDOB / CSMC: "
                    + " / ".join(_f(z[c]) for c in names) + "; pitch (deg): " + " / ".join(_f(th[c]) for c in names))
    out.append(_claim("liu2019", "MACSMC-NDOB < CSMC-NDOB < CSMC in heave and pitch error (χ = 45°, Tables 3–4)",
                      ix, list(names.values()), l1))

    rate = {(c, q): f"liu2019-control-rate.{c}-{q}" for c in names for q in ("nominal", "perturbed")}

    def l_rate():
        miss = []
        for q in ("nominal", "perturbed"):
            for m in ("ss_rmse", "ss_mae"):
                for ch, unit in (("z", "m"), ("theta", "deg")):
                    v = [ix.get(rate[(c, q)], m, ch) for c in names]
                    if not v[0] < v[1] < v[2]:
                        miss.append(f"{q} {'RMSE' if m == 'ss_rmse' else 'mean |e|'} {ch}: "
                                    + " / ".join(_f(x) for x in v) + f" {unit}")
        return not miss, (f"{8 - len(miss)} of 8 orderings hold (RMSE and mean |e|, heave and pitch, nominal "
                          "and perturbed)" + (("; missed: " + "; ".join(miss)) if miss else ""))
    out.append(_claim("liu2019", "… the same ordering with the controllers sampled at 20 Hz instead of 1 kHz "
                                 "(study liu2019-control-rate)", ix, list(rate.values()), l_rate))
    servo = {c: f"liu2019-flap-servo.{c}-60dps" for c in names}
    servo30 = {c: f"liu2019-flap-servo.{c}-30dps" for c in names}

    def l_servo():
        z = {c: ix.get(s, "ss_rmse", "z") for c, s in servo.items()}
        th = {c: ix.get(s, "ss_rmse", "theta") for c, s in servo.items()}
        th30 = {c: ix.get(s, "ss_rmse", "theta") for c, s in servo30.items()}
        ok = all(z["macsmc-ndob"] < z[c] and th["macsmc-ndob"] < th[c] for c in ("csmc-ndob", "csmc"))
        return ok, ("RMS heave (m) MACSMC-NDOB / CSMC-NDOB / CSMC: " + " / ".join(_f(z[c]) for c in names)
                    + "; pitch (deg): " + " / ".join(_f(th[c]) for c in names)
                    + "; at 30 °/s the pitch ranking turns: " + " / ".join(_f(th30[c]) for c in names))
    out.append(_claim("liu2019", "… with a flap servo (±25°, 60 °/s, control at 100 Hz; study liu2019-flap-servo): "
                                 "MACSMC-NDOB has the lowest heave and pitch error", ix,
                      list(servo.values()) + list(servo30.values()), l_servo))

    def l2():
        a, b = ix.all(names["macsmc-ndob"], "chattering"), ix.all(names["csmc"], "chattering")
        pk = ix.all(names["macsmc-ndob"], "max_abs_input")
        ok = _sum(a) < _sum(b) and all(v is not None and v < 10.0 for v in pk.values())
        return ok, (f"flap chattering MACSMC-NDOB {_f(_sum(a))} vs CSMC {_f(_sum(b))} deg/s; peak flap angles "
                    + ", ".join(f"{k} {_f(v)}°" for k, v in pk.items()))
    out.append(_claim("liu2019", "MACSMC-NDOB is chattering-free and needs only a few degrees of flap", ix,
                      [names["macsmc-ndob"], names["csmc"]], l2))
    pert = "liu2019-chi45.macsmc-ndob-perturbed"

    def l3():
        rel = [abs(ix.get(pert, "ss_rmse", d) - ix.get(names["macsmc-ndob"], "ss_rmse", d))
               / ix.get(names["macsmc-ndob"], "ss_rmse", d) for d in ("z", "theta")]
        return max(rel) < 0.1, f"change of the RMS heave / pitch error under ±10 % parameters: " \
                               f"{100 * rel[0]:.2g} % / {100 * rel[1]:.2g} %"
    out.append(_claim("liu2019", "MACSMC-NDOB is robust to ±10 % model perturbation", ix, [pert, names["macsmc-ndob"]],
                      l3))

    # ---- Tugal et al. 2022
    def t_norm(exp):
        p, s = f"tugal2022-{exp}.pid", f"tugal2022-{exp}.smc-tde"

        def d():
            a, b = ix.get(s, "error_norm", "all"), ix.get(p, "error_norm", "all")
            return a < b, f"error norm SMC-TDE {_f(a)} vs PID {_f(b)} (Table II: " + (
                "3.91 vs 6.83)" if exp == "circle" else "5.27 vs 7.85)")
        return d, [p, s]
    d, need = t_norm("circle")
    out.append(_claim("tugal2022", "Exp. 1 (circle, progressive wave): SMC-TDE tracks better than PID", ix, need, d))
    d, need = t_norm("vertical")
    out.append(_claim("tugal2022", "Exp. 2 (vertical, extreme waves after 20 s): SMC-TDE tracks better than PID",
                      ix, need, d))

    def t3():
        a = ix.get("tugal2022-vertical.smc-tde", "control_effort", "all")
        b = ix.get("tugal2022-vertical.pid", "control_effort", "all")
        return a <= b, f"control effort Σ‖τ‖² SMC-TDE {_f(a)} vs PID {_f(b)}"
    out.append(_claim("tugal2022", "SMC-TDE needs no more control effort than PID (Exp. 2)", ix,
                      ["tugal2022-vertical.smc-tde", "tugal2022-vertical.pid"], t3))

    ext = {(c, v): f"tugal2022-extreme.{c}-node-limit-t200{v}" for c in ("pid", "smc-tde") for v in ("", "-lag")}

    def t_ext():
        ok, parts = True, []
        for v, what in (("", "T200"), ("-lag", "T200 + lag")):
            s, p = ext[("smc-tde", v)], ext[("pid", v)]
            a, b = ix.get(s, "error_norm", "all"), ix.get(p, "error_norm", "all")
            ea, eb = ix.get(s, "control_effort", "all"), ix.get(p, "control_effort", "all")
            fa, fb = ix.get(s, "saturation_fraction", "all"), ix.get(p, "saturation_fraction", "all")
            ok &= a < b and ea <= eb
            parts.append(f"{what}: error norm {_f(a)} vs {_f(b)}, effort {_f(ea)} vs {_f(eb)}, saturated "
                         f"{100 * fa:.2g} % vs {100 * fb:.2g} % of samples")
        scan = [(v, ix.get(f"tugal2022-extreme-scan.smc-tde-x{v}", "error_norm", "all"),
                 ix.get(f"tugal2022-extreme-scan.pid-x{v}", "error_norm", "all"))
                for v in ("1.3", "1.45", "1.7", "1.85")]
        scan = [x for x in scan if x[1] is not None and x[2] is not None]
        if scan:
            parts.append("antinode 1.30–1.85 m away instead of 1.56 m (tugal2022-extreme-scan): SMC-TDE ahead in "
                         f"{sum(a < b for _, a, b in scan)} of {len(scan)} (" + ", ".join(
                             f"{v} m: {_f(a)} vs {_f(b)}" for v, a, b in scan) + ")")
        return ok, "SMC-TDE vs PID, " + "; ".join(parts) + " (below saturation PID leads under every wave tried)"
    out.append(_claim("tugal2022", "… Exp. 2 in saturating waves (standing wave at its limiting steepness, "
                                   "vehicle at a node, T200 thrusters; study tugal2022-extreme): SMC-TDE tracks "
                                   "better with no more effort", ix, list(ext.values()), t_ext))

    # ---- Tan et al. 2025
    def tpos(a, b, case, what):
        def d():
            x, y = ix.get(a, "ss_position_rmse", "xy"), ix.get(b, "ss_position_rmse", "xy")
            return x < y, f"{case} RMS position error after 20 s: {what} {_f(x)} m vs {_f(y)} m"
        return d
    out.append(_claim("tan2025", "S1: AFONFTSMC tracks with lower position error than NTSMC", ix,
                      ["tan2025-s1.afonftsmc", "tan2025-s1.ntsmc"],
                      tpos("tan2025-s1.afonftsmc", "tan2025-s1.ntsmc", "S1", "AFONFTSMC vs NTSMC")))
    out.append(_claim("tan2025", "S2: AFONFTSMC tracks with lower position error than backstepping", ix,
                      ["tan2025-s2.afonftsmc", "tan2025-s2.backstepping"],
                      tpos("tan2025-s2.afonftsmc", "tan2025-s2.backstepping", "S2", "AFONFTSMC vs backstepping")))
    out.append(_claim("tan2025", "S2: the NLDO improves tracking (with vs without)", ix,
                      ["tan2025-s2.afonftsmc", "tan2025-s2.afonftsmc-no-nldo"],
                      tpos("tan2025-s2.afonftsmc", "tan2025-s2.afonftsmc-no-nldo", "S2", "with vs without NLDO")))

    def tch():
        a, b = ix.all("tan2025-s1.afonftsmc", "chattering"), ix.all("tan2025-s1.ntsmc", "chattering")
        return _sum(a) < _sum(b), "S1 chattering index per input AFONFTSMC vs NTSMC: " + ", ".join(
            f"{k} {_f(a[k])} vs {_f(b.get(k))}" for k in a)
    out.append(_claim("tan2025", "AFONFTSMC chatters less than NTSMC", ix,
                      ["tan2025-s1.afonftsmc", "tan2025-s1.ntsmc"], tch))

    def tch_bl():
        a, b = ix.all("tan2025-s1.afonftsmc-bl", "chattering"), ix.all("tan2025-s1.ntsmc-bl", "chattering")
        pa = ix.get("tan2025-s1.afonftsmc-bl", "ss_position_rmse", "xy")
        pb = ix.get("tan2025-s1.ntsmc-bl", "ss_position_rmse", "xy")
        return _sum(a) < _sum(b) and pa < pb, (
            f"sum over inputs {_f(_sum(a))} vs {_f(_sum(b))} (" + ", ".join(f"{k} {_f(a[k])} vs {_f(b.get(k))}"
                                                                        for k in a)
            + f"); position error {_f(pa)} vs {_f(pb)} m")
    out.append(_claim("tan2025", "… with the same boundary layer sat(s/0.05) in both: AFONFTSMC chatters less and "
                                 "still tracks better (A-8 variant)", ix,
                      ["tan2025-s1.afonftsmc-bl", "tan2025-s1.ntsmc-bl"], tch_bl))
    s3 = ["tan2025-s3.afonftsmc.USV1", "tan2025-s3.afonftsmc.USV2"]

    def tcl():
        cl = {(s, c): v for s in s3 for c, v in ix.all(s, "min_clearance").items()}
        worst = min(cl.items(), key=lambda kv: kv[1])
        return worst[1] > 0, (f"{len(cl)} clearances (obstacles and the other vessel), smallest "
                              f"{_f(worst[1])} m ({worst[0][0].rsplit('.', 1)[1]} to {worst[0][1]})")
    out.append(_claim("tan2025", "S3: both vessels keep clear of every obstacle and of each other", ix, s3, tcl))

    def trec():
        rec = {(s, c): v for s in s3 for c, v in ix.all(s, "recovery_time").items()}
        bad = [k for k, v in rec.items() if v is None or v > 25.0]
        mx = max((v for v in rec.values() if v is not None), default=0.0)
        return not bad, (f"{len(rec)} avoidance events; longest recovery to ‖e‖ < 0.2 m of the nominal path "
                         f"{_f(mx)} s (stated bound 25 s)" + (f"; not recovered: {bad}" if bad else ""))
    out.append(_claim("tan2025", "S3: tracking recovers (error < 0.2 m) within 25 s after each avoidance", ix, s3,
                      trec))
    return out


# ------------------------------------------------------------------------------------- HTML
_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0;color:#1a1a1a;background:#fafafa}
header{background:#0b3d5c;color:#fff;padding:18px 32px}header h1{margin:0 0 4px;font-size:22px}
header p{margin:0;opacity:.85;font-size:13px}main{padding:8px 32px 48px;max-width:1200px}
h2{border-bottom:2px solid #0b3d5c;padding-bottom:4px;margin-top:36px}h3{margin-top:24px}
table{border-collapse:collapse;margin:8px 0 16px;font-size:13px;background:#fff}
th,td{border:1px solid #d0d7de;padding:4px 8px;text-align:left;vertical-align:top}th{background:#eef2f5}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.holds{color:#0a6b2b;font-weight:600}.fails{color:#a11;font-weight:600}.notrun{color:#777}
figure{display:inline-block;margin:8px 12px 16px 0;max-width:100%}figure img{max-width:560px;width:100%;
border:1px solid #d0d7de;background:#fff}figcaption{font-size:12px;color:#555}
nav a{margin-right:14px;color:#0b3d5c}code{background:#eef2f5;padding:0 3px;border-radius:3px}
details{margin:8px 0}.small{font-size:12px;color:#555}
"""

_CHECK_JS = """
window.__errors=[];window.addEventListener('error',function(e){window.__errors.push(String(e.message||e));});
window.addEventListener('load',function(){var imgs=document.images,bad=[];for(var i=0;i<imgs.length;i++){
if(!(imgs[i].complete&&imgs[i].naturalWidth>0)){bad.push(imgs[i].getAttribute('src'));}}
document.body.setAttribute('data-images',String(imgs.length));
document.body.setAttribute('data-bad-images',bad.join(' '));
document.body.setAttribute('data-errors',String(window.__errors.length));document.body.setAttribute('data-ready','1');});
"""


def _e(s: Any) -> str:
    return html.escape(str(s))


def _paper_note(paper: str, records: list[dict[str, Any]]) -> str:
    """A measured explanation for a paper's section, built from the records (empty where they are missing)."""
    if paper != "tan2025":
        return ""
    ix = _Index(records)
    m = "ss_position_rmse"
    v = {k: ix.get(sc, m, "xy") for k, sc in (
        ("a1", "tan2025-s1.afonftsmc"), ("n1", "tan2025-s1.ntsmc"), ("a2", "tan2025-s2.afonftsmc"),
        ("n2", "tan2025-s2.ntsmc"), ("w10", "tan2025-memory.window-10s"), ("w1", "tan2025-memory.window-1s"),
        ("nn", "tan2025-s2.afonftsmc-no-nldo"))}
    if any(x is None for x in v.values()):
        return ""
    return (f"Why NTSMC beats AFONFTSMC on S2 but not on S1 (steady-state position RMSE, measured): AFONFTSMC "
            f"with the spec's full fractional memory (A-6) sits at the same floor on both paths, {_f(v['a1'])} m "
            f"(S1) and {_f(v['a2'])} m (S2); what changes is NTSMC, {_f(v['n1'])} m on S1 against {_f(v['n2'])} m "
            f"on S2. The floor is the memory's: on S2 a 1 s window gives {_f(v['w1'])} m and a 10 s window a limit "
            f"cycle of {_f(v['w10'])} m (tan2025-memory); without the NLDO it is {_f(v['nn'])} m. No window is "
            "picked here to change the verdict.")


def _robust_cell(c: Claim) -> str:
    if c.holds is None:
        return "—"
    return _e(c.robustness) + (f'<br><span class="small">{_e(c.robustness_detail)}</span>'
                               if c.robustness_detail else "")


def _status(h: bool | None, verdict: str = "not run") -> str:
    if h is None:
        return f'<span class="notrun">{_e(verdict)}</span>'
    return '<span class="holds">holds</span>' if h else '<span class="fails">does not hold</span>'


def _fmt_option(v: Any) -> str:
    if isinstance(v, dict):
        return "; ".join(f"{k} = {_fmt_option(x)}" for k, x in v.items())
    if isinstance(v, float):
        return _f(v)
    return str(v)


def _ambiguities(out: Path, runs: list[dict[str, Any]], paper: str) -> dict[str, dict[str, list[str]]]:
    """A-n (or option name) -> {choice text: [scenario, ...]} over the paper's runs."""
    table: dict[str, dict[str, list[str]]] = {}
    seen: set[str] = set()
    for r in runs:
        if r.get("paper") != paper:
            continue
        src = r.get("fleet") or r["scenario"]
        if src in seen:
            continue
        seen.add(src)
        p = out / f"{_safe(src)}.scenario.json"
        if not p.exists():
            continue
        try:
            opts = json.loads(p.read_text(encoding="utf-8")).get("options", {})
            opts.items()
        except (OSError, UnicodeDecodeError, ValueError, AttributeError):  # damaged: its options are not shown
            continue
        for k, v in (opts.get("ambiguities") or {}).items():
            table.setdefault(k, {}).setdefault(_fmt_option(v), []).append(src)
        for k, v in opts.items():
            if k in ("ambiguities", "controller_label", "preset", "fleet"):
                continue
            table.setdefault(f"option {k}", {}).setdefault(_fmt_option(v), []).append(src)
    return table


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _akey(k: str) -> tuple:
    if k.startswith("A-"):
        try:
            return (0, int(k[2:]), k)
        except ValueError:
            return (0, 999, k)
    return (1, 0, k)


#: (metric, channel, header) of a comparison's table; channel "sum" adds the metric over every DOF
_CMP_HEADLINE = (("error_norm", "all", "error norm"), ("ss_position_rmse", "xy", "steady-state xy RMSE (m)"),
                 ("chattering", "sum", "chattering, sum over DOFs"), ("control_effort", "all", "effort"))
#: the headline of a path-following comparison (see marinesmc.guidance and the metrics it adds)
_PATH_HEADLINE = (("cross_track_rmse", "path", "cross-track RMSE (m)"),
                  ("ss_cross_track_rmse", "path", "last-leg cross-track RMSE (m)"),
                  ("rmse", "psi", "heading error RMSE (rad)"), ("surge_speed_rmse", "u", "surge speed RMSE (m/s)"),
                  ("control_energy", "N", "yaw effort ∫N² dt (N² m² s)"), ("chattering", "N", "yaw chattering (N m/s)"),
                  ("saturation_fraction", "all", "propellers saturated (fraction of samples)"))
#: comparisons that no paper makes, each a shipped study: (study, what it compares, its table's columns).
#: Their table is measurement only (no verdict); the controllers keep the gains their study gives them.
#: A study's figures (marinesmc.beyond) are shown with its table.
COMPARISONS = (
    ("super-twisting-zhou2024-case2", "Super-twisting SMC (Levant 1993, k1 = 3, k2 = 4.4, no observer) against "
     "FSMC-FDO and CSMC on Zhou & Mu's case 2 (6-DOF ROV, sinusoidal disturbance)", _CMP_HEADLINE),
    ("otter-los", "Path following with an underactuated USV: Fossen's Otter (two propellers, vehicle file otter) on "
     "a lawn-mower path (three 150 m legs, 20 m apart) in a 0.3 m/s cross current, 1.5 m/s; integral LOS (ILOS, "
     "Delta = 10 m, kappa = 0.2 m/s) or plain LOS guidance, the heading and surge speed driven by a PID or by Zhou "
     "& Mu's fast-reaching-law SMC (still-water nominal model, k = 2 rad/s² on the heading)", _PATH_HEADLINE),
)


def _comparison_rows(records: list[dict[str, Any]], study: str, headline: tuple = _CMP_HEADLINE
                     ) -> list[tuple[str, list[float | None]]]:
    """(variant label, headline values) of a comparison study's runs, in run order."""
    ix = _Index(records)
    rows = []
    labels: dict[str, str] = {}
    for r in records:
        if r["scenario"].startswith(study + "."):
            labels.setdefault(r["scenario"], r.get("controller") or r["scenario"].rsplit(".", 1)[-1])
    if len(set(labels.values())) < len(labels):  # labels that repeat (one controller, two conditions): variants
        labels = {sc: sc.rsplit(".", 1)[-1] for sc in labels}
    for sc, label in labels.items():
        rows.append((label, [ix.value(sc, m, c) for m, c, _ in headline]))
    return rows


def _comparison_parts(records: list[dict[str, Any]], figs: list[Path] | None = None
                      ) -> tuple[list[str], list[str]]:
    """(summary rows, section) of the comparisons beyond the papers whose runs are in ``records``; a study's
    figures (``beyond_<study>_*.png`` among ``figs``) follow its table."""
    summary: list[str] = []
    section: list[str] = []
    for study, what, headline in COMPARISONS:
        rows = _comparison_rows(records, study, headline)
        if not rows:
            continue
        best = []
        for j in range(len(headline)):
            have = [(v[j], lab) for lab, v in rows if v[j] is not None]
            best.append(min(have)[1] if have else None)
        summary.append(f"<tr><td>{_e(study)}</td><td>{_e(what)}</td><td>" + "; ".join(
            f"{_e(head)}: lowest {_e(b)} (" + ", ".join(f"{_e(lab)} {_f(v[j])}" for lab, v in rows) + ")"
            for j, ((_, _, head), b) in enumerate(zip(headline, best, strict=True)) if b is not None)
            + "</td></tr>")
        section.append(f'<h3 id="cmp-{_e(study)}">{_e(study)}</h3><p>{_e(what)}. Lowest value of each column in '
                       "bold.</p><table><tr><th>controller</th>"
                       + "".join(f"<th>{_e(h)}</th>" for _, _, h in headline) + "</tr>")
        for lab, v in rows:
            section.append(f"<tr><td>{_e(lab)}</td>" + "".join(
                f"<td class=num>{'<b>' if best[j] == lab else ''}{_f(x)}{'</b>' if best[j] == lab else ''}</td>"
                for j, x in enumerate(v)) + "</tr>")
        section.append("</table>")
        for f in (f for f in figs or [] if f.name.startswith(f"beyond_{study}_")):
            section.append(f'<figure><img src="figures/{_e(f.name)}" alt="{_e(f.stem)}" loading="eager">'
                           f"<figcaption>{_e(f.stem)}</figcaption></figure>")
    if section:
        section.insert(0, '<h2 id="beyond">Comparisons beyond the papers</h2><p class=small>Studies that no paper '
                          "publishes; measured values only, no verdict.</p>")
    return summary, section


#: the headline metrics of the findings table: (metric, channel); channel "*" is every DOF's own row,
#: "sum" the metric added over the DOFs
_FIND_HEADLINE = (("ss_position_rmse", "xy"), ("position_rmse", "xy"), ("rmse", "*"), ("error_norm", "all"),
                  ("chattering", "sum"), ("control_effort", "all"))


#: the least difference that counts for the error metrics (m or rad; error norm: mixed): below a
#: millimetre both runs track alike, whatever the ratio of two near-zero numbers
_FIND_FLOOR = {"ss_position_rmse": 1e-3, "position_rmse": 1e-3, "rmse": 1e-3, "error_norm": 1e-3}


@dataclass
class Finding:
    """Where a baseline (or another reading of the spec) does better than the paper's proposed method."""

    study: str
    condition: str  # what the two runs share (the variant name without the controller), "" if nothing
    kind: str  # "baseline": another controller; "reading": the proposed controller under another reading
    metric: str
    channel: str
    proposed: str  # scenario of the proposed method (or the spec's reading)
    proposed_value: float
    other: str  # scenario that does better
    other_value: float

    @property
    def ratio(self) -> float:
        """proposed / other (> 1: the other is better by this factor)."""
        return self.proposed_value / self.other_value if self.other_value else math.inf


def _proposed_of(paper: str | None) -> str | None:
    if not paper:
        return None
    from marinesmc.studies.papers import paper_module

    mod = paper_module(paper)
    return getattr(mod, "PROPOSED", None) if mod is not None else None


def _reference_of(study: str) -> str | None:
    from marinesmc.scenario.load import study_info
    from marinesmc.scenario.ids import builtin_study_path

    return study_info(study).reference if builtin_study_path(study) is not None else None


def _headline_values(ix: _Index, sc: str) -> dict[tuple[str, str], float]:
    out: dict[tuple[str, str], float] = {}
    for m, c in _FIND_HEADLINE:
        vals = ix.all(sc, m) if c == "*" else {c: ix.value(sc, m, c)}
        out.update(((m, ch), v) for ch, v in vals.items() if v is not None)
    return out


def findings(records: list[dict[str, Any]], runs: list[dict[str, Any]],
             proposed: dict[str, str | None] | None = None, references: dict[str, str | None] | None = None,
             min_ratio: float = 1.1) -> list[Finding]:
    """Every headline metric of every study where a baseline beats the paper's proposed controller run
    under the same condition (the variant's name without the controller: "nominal", "perturbed", ...),
    and where, in a study whose variants all run the proposed controller, another reading beats the
    study's ``reference`` variant (the spec's own). ``proposed`` (paper -> preset controller) and
    ``references`` (study -> variant) default to the papers' and studies' declarations; runs carry
    ``study``, ``paper`` and ``controller_option`` (the preset's controller). Only where the other is
    better by ``min_ratio`` or more (10 %: below that, sampling and solver noise) and, for the error
    metrics, by at least 1 mm or 1 mrad (:data:`_FIND_FLOOR`). Sorted by study, then by how much better
    the other does."""
    ix = _Index(records)
    by_study: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        if r.get("study") and not r.get("failed") and not monte_carlo_group(r["scenario"]):
            by_study.setdefault(r["study"], []).append(r)
    out: list[Finding] = []
    for study, rs in by_study.items():
        paper = rs[0].get("paper")
        prop = proposed.get(paper) if proposed is not None else _proposed_of(paper)
        ref = references.get(study) if references is not None else _reference_of(study)
        if prop is None:
            continue
        groups: dict[str, list[tuple[str, str | None]]] = {}
        for r in rs:
            variant = r["scenario"].split(".", 1)[1] if "." in r["scenario"] else r["scenario"]
            opt = r.get("controller_option")
            cond = variant.replace(opt, "", 1).strip("-") if opt and opt in variant else variant
            groups.setdefault(cond if opt != prop or not ref else "", []).append((r["scenario"], opt))
        pairs: list[tuple[str, str, str, str]] = []  # (condition, kind, proposed scenario, other scenario)
        for cond, members in groups.items():
            props = [sc for sc, o in members if o == prop]
            if ref:  # one controller, several readings: each against the spec's
                base = [sc for sc in props if sc.split(".", 1)[-1] == ref]
                pairs += [(sc.split(".", 1)[-1], "reading", base[0], sc) for sc in props if base and sc != base[0]]
            elif len(props) == 1:
                pairs += [(cond, "baseline", props[0], sc) for sc, o in members if o is not None and o != prop]
        for cond, kind, a, b in pairs:
            va, vb = _headline_values(ix, a), _headline_values(ix, b)
            for (m, c), x in va.items():
                y = vb.get((m, c))
                if y is not None and y < x and (y <= 0 or x / y >= min_ratio) and x - y >= _FIND_FLOOR.get(m, 0.0):
                    out.append(Finding(study, cond, kind, m, c, a, x, b, y))
    out.sort(key=lambda f: (f.study, -f.ratio))
    return out


def _findings_digest(fs: list[Finding]) -> str:
    """One line per study: how many rows, and its largest (the other's best ratio)."""
    best: dict[str, tuple[Finding, int]] = {}
    for f in fs:
        b, n = best.get(f.study, (f, 0))
        best[f.study] = (f if f.ratio > b.ratio else b, n + 1)
    items = []
    for st, (f, n) in sorted(best.items(), key=lambda kv: -kv[1][0].ratio):
        items.append(f"<li>{_e(st)}: {n} row{'s' if n > 1 else ''}; largest {_e(f.metric)}.{_e(f.channel)}"
                     f"{' (' + _e(f.condition) + ')' if f.condition else ''}: {_e(f.proposed.split('.', 1)[-1])} "
                     f"{_f(f.proposed_value)} against {_e(f.other.split('.', 1)[-1])} {_f(f.other_value)} "
                     f"({_f(f.ratio)}×)</li>")
    return '<ul id="findings-digest">' + "".join(items) + "</ul>"


def _findings_table(fs: list[Finding]) -> list[str]:
    if not fs:
        return []
    rows = "".join(
        f"<tr><td>{_e(f.study)}</td><td>{_e(f.condition)}</td><td>{_e(f.metric)}</td><td>{_e(f.channel)}</td>"
        f"<td>{_e(f.proposed.split('.', 1)[-1])}</td><td class=num>{_f(f.proposed_value)}</td>"
        f"<td>{_e(f.other.split('.', 1)[-1])}{' (reading)' if f.kind == 'reading' else ''}</td>"
        f"<td class=num>{_f(f.other_value)}</td><td class=num>{_f(f.ratio)}</td></tr>" for f in fs)
    return ['<h2 id="findings">Findings beyond the papers\' claims</h2><p>Every headline metric (RMS position or '
            "tracking error, error norm, chattering summed over the DOFs, effort) for which a baseline beats the "
            "paper's proposed controller by 10 % or more (and, for errors, by at least 1 mm or 1 mrad) under the "
            "same condition, or another reading of the spec "
            "beats the spec's own (marked reading); computed from the metric records. Ratio: proposed / other."
            "</p>" + _findings_digest(fs) + f"<details{' open' if len(fs) <= 30 else ''}><summary>all {len(fs)} rows, "
            f"{len({f.study for f in fs})} studies</summary>" + '<table id="findings-table"><tr><th>study'
            "</th><th>condition</th><th>metric</th><th>channel</th><th>proposed</th><th>value</th><th>better</th>"
            "<th>value</th><th>ratio</th></tr>" + rows + "</table></details>"]


#: fault studies (see marinesmc.faults), each a shipped study whose variants are ``<controller>-<fault case>``
#: (case ``nominal``: no fault): (study, what it compares). Measurement only, no verdict.
FAULT_STUDIES = (
    ("faults-bluerov2", "PID and SMC-TDE on Tugal et al.'s Exp. 1 circle (BlueROV2 Heavy, 8 thrusters): thruster T1 "
     "lost at 20 s; T1 and T5 at 50 % efficiency from 20 s; the DVL (body velocity) frozen for 30-32 s; "
     "the 200 ms pose delay jittered by ±100 ms per sample"),
    ("faults-zhou2024-case2", "FSMC-FDO and CSMC on Zhou & Mu's case 2 (6-DOF ROV, no thruster chain) with "
     "thruster-equivalent channel faults: surge force X at 50 % efficiency from 30 s; heave force Z stuck for "
     "40-42 s; yaw moment N lost for 40-45 s"),
)
#: (metric, channel, header) of a fault study's table; metric "ratio" is the error norm over the same
#: controller's error norm without a fault
_FAULT_HEADLINE = (("error_norm", "all", "error norm"), ("ratio", "all", "error norm / no fault"),
                   ("ss_position_rmse", "xy", "steady-state xy RMSE (m)"), ("max_abs_error", "x", "max |e_x| (m)"),
                   ("control_effort", "all", "effort Σ‖τ‖²"))


def _fault_cases(records: list[dict[str, Any]], study: str) -> tuple[list[str], list[str], dict]:
    """(fault cases, controllers, (case, controller) -> scenario) of a fault study's runs, in run order;
    a variant ``<controller>-<case>`` is split at its controller label (lower case)."""
    cases: dict[str, None] = {}
    ctrls: dict[str, None] = {}
    where: dict[tuple[str, str], str] = {}
    for r in records:
        sc = r["scenario"]
        if not sc.startswith(study + ".") or monte_carlo_group(sc):
            continue
        variant = sc[len(study) + 1:]
        label = r.get("controller") or ""
        pre = label.lower() + "-"
        case = variant[len(pre):] if label and variant.lower().startswith(pre) else variant
        cases.setdefault(case, None)
        ctrls.setdefault(label, None)
        where[(case, label)] = sc
    return list(cases), list(ctrls), where


def _fault_value(ix: _Index, where: dict, case: str, ctrl: str, m: str, c: str) -> float | None:
    """A headline value of one fault case and controller (None where not run or undefined)."""
    sc = where.get((case, ctrl))
    if sc is None:
        return None
    if m == "ratio":
        a, b = ix.get(sc, "error_norm", "all"), ix.get(where.get(("nominal", ctrl), ""), "error_norm", "all")
        return a / b if a is not None and b else None
    return ix.get(sc, m, c)


def _faults_section(records: list[dict[str, Any]]) -> list[str]:
    """Per fault study: per fault case and controller the headline metrics (from the records; a failed run
    shows its time of failure), the lowest of each metric and case in bold."""
    ix = _Index(records)
    parts: list[str] = []
    for study, what in FAULT_STUDIES:
        cases, ctrls, where = _fault_cases(records, study)
        if not cases:
            continue

        lower = dict.fromkeys(ctrls, 0)
        n_cmp = 0
        rows = []
        for case in cases:
            cells = []
            for m, c, _ in _FAULT_HEADLINE:
                vals = [_fault_value(ix, where, case, k, m, c) for k in ctrls]
                have = [v for v in vals if v is not None]
                best = min(have) if len(have) > 1 else None
                for k, v in zip(ctrls, vals, strict=True):
                    sc = where.get((case, k))
                    failed = ix.get(sc, "failed_at", "t") if sc else None
                    if failed is not None:
                        cells.append(f"<td class=fails>failed at {_f(failed)} s</td>")
                    else:
                        b = best is not None and v == best
                        cells.append(f"<td class=num>{'<b>' if b else ''}{_f(v)}{'</b>' if b else ''}</td>")
            en = {k: _fault_value(ix, where, case, k, "error_norm", "all") for k in ctrls}
            if case != "nominal" and all(v is not None for v in en.values()) and len(en) > 1:
                n_cmp += 1
                lower[min(en, key=lambda k: en[k])] += 1
            rows.append(f"<tr><td>{_e(case)}</td>" + "".join(cells) + "</tr>")
        parts.append(f'<h3 id="faults-{_e(study)}">{_e(study)}</h3><p>{_e(what)}. Lowest value of each metric and '
                     "case in bold. Lower error norm under a fault: " + ", ".join(
                         f"{_e(k)} in {lower[k]} of {n_cmp} cases" for k in ctrls) + ".</p>")
        parts.append("<table><tr><th rowspan=2>fault case</th>" + "".join(
            f"<th colspan={len(ctrls)}>{_e(h)}</th>" for _, _, h in _FAULT_HEADLINE) + "</tr><tr>"
            + "".join(f"<th>{_e(k)}</th>" for _ in _FAULT_HEADLINE for k in ctrls) + "</tr>" + "".join(rows)
            + "</table>")
    if parts:
        parts.insert(0, '<h2 id="faults">Faults</h2><p class=small>Controllers facing actuator and sensor faults '
                        "(timed <code>[[faults]]</code> events; the schedule of each run is in its provenance and "
                        "its Parquet file holds a 0/1 column per fault). Measured values only, no verdict; "
                        "“nominal” is the same run without a fault.</p>")
    return parts


#: metrics shown for Monte Carlo studies (those a run has), in this order
_MC_HEADLINE = ("error_norm", "ss_position_rmse", "ss_rmse", "ss_mae", "control_effort", "saturation_fraction",
                "min_clearance")


#: tuned comparisons (issue 15): (study, what, proposed variant, its label, other variant, its label). Each study
#: holds both controllers with the paper's gains (<v>-default) and each search's best gains (<v>-tuned-sN), written
#: by examples/tuned_comparisons.py under one budget, objective and effort limit.
TUNED = (
    ("tuned-tugal2022-circle", "Tugal et al. Exp. 1 (circle, progressive wave, 200 ms delay)", "smc-tde", "SMC-TDE",
     "pid", "PID"),
    ("tuned-tugal2022-vertical", "Tugal et al. Exp. 2 (vertical, standing wave)", "smc-tde", "SMC-TDE", "pid", "PID"),
    ("tuned-zhou2024-case3", "Zhou & Mu case 3 (6-DOF ROV, helix)", "fsmc-fdo", "FSMC-FDO", "csmc", "CSMC"),
)


def tuned_verdicts(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per tuned comparison: the error norm of each controller with the paper's gains and after each search, and
    whether the paper's ranking (the proposed controller lower) holds with the paper's gains and after tuning:
    "survives" (lower after every search), "reversed" (higher after every search) or "undecided"."""
    ix = _Index(records)
    out = []
    for study, what, prop, plab, other, olab in TUNED:
        names = {r["scenario"] for r in records if r["scenario"].startswith(study + ".")}
        seeds = sorted({int(m.group(1)) for n in names for m in [re.match(rf"{re.escape(study)}\.{re.escape(prop)}"
                                                                      r"-tuned-s(\d+)$", n)] if m})
        if not names:
            continue

        def val(v: str, tag: str, study: str = study) -> float | None:
            return ix.value(f"{study}.{v}-{tag}", "error_norm", "all")

        row = {"study": study, "what": what, "proposed": plab, "other": olab, "seeds": seeds,
               "default": {plab: val(prop, "default"), olab: val(other, "default")},
               "tuned": {plab: [val(prop, f"tuned-s{s_}") for s_ in seeds],
                         olab: [val(other, f"tuned-s{s_}") for s_ in seeds]}}
        pairs = list(zip(row["tuned"][plab], row["tuned"][olab], strict=True))
        if not pairs or any(a is None or b is None for a, b in pairs):
            row["verdict"] = "not run"
        elif all(a < b for a, b in pairs):
            row["verdict"] = "survives"
        elif all(a > b for a, b in pairs):
            row["verdict"] = "reversed"
        else:
            row["verdict"] = "undecided"
        d = row["default"]
        row["paper_gains"] = None if None in d.values() else ("proposed lower" if d[plab] < d[olab]
                                                               else "proposed not lower")
        out.append(row)
    return out


def _tuned_section(records: list[dict[str, Any]]) -> list[str]:
    rows = tuned_verdicts(records)
    if not rows:
        return []
    parts = ['<h2 id="tuned">Tuned comparisons</h2><p class=small>Each controller tuned under the same budget, '
             "objective and effort limit (examples/tuned_comparisons.py: Optuna TPE, the same gain groups, 60 trials "
             "per search, seeds 0-2; objective error_norm.all + 100 max(0, control_effort.all / E - 1), E the larger "
             "default effort). Values: the error norm. <b>survives</b>: the paper's proposed controller is lower "
             "after every search; <b>reversed</b>: higher after every search; otherwise <b>undecided</b>.</p>"
             "<table><tr><th>comparison</th><th>controller</th><th>paper's gains</th><th>tuned, by seed</th>"
             "<th>paper's ranking after tuning</th></tr>"]
    for r in rows:
        for j, lab in enumerate((r["proposed"], r["other"])):
            parts.append(f"<tr><td>{_e(r['what']) if j == 0 else ''}</td><td>{_e(lab)}</td>"
                         f"<td class=num>{_f(r['default'][lab])}</td><td class=num>"
                         + " / ".join(_f(v) for v in r["tuned"][lab]) + "</td>"
                         + (f"<td rowspan=2><b>{_e(r['verdict'])}</b></td>" if j == 0 else "") + "</tr>")
    parts.append("</table>")
    return parts


#: the metric a sweep section plots where its study names none: the first of these its runs have
_SWEEP_METRICS = (("ss_position_rmse", "xy"), ("error_norm", "all"), ("position_rmse", "xy"))


def _sweep_metric(records: list[dict[str, Any]], names: set[str], asked: str | None) -> tuple[str, str] | None:
    have = {(r["metric"], r["channel"]) for r in records if r["scenario"] in names and r["value"] is not None}
    if asked:
        m, _, c = asked.partition(".")
        return (m, c) if (m, c) in have else None
    for mc in _SWEEP_METRICS:
        if mc in have:
            return mc
    ss = sorted(c for m, c in have if m == "ss_rmse")
    return ("ss_rmse", ss[0]) if ss else None


def sweep_table(records: list[dict[str, Any]], runs: list[dict[str, Any]], study: str
                ) -> tuple[list[str], tuple[str, str] | None, list[dict[str, Any]]]:
    """A sweep study's points: (axis keys, (metric, channel), rows). Each row holds the variant, the point
    (axis key -> value), the metric's mean over the point's runs (its Monte Carlo draws, or the one run),
    the number of runs with a value, and the number that failed."""
    mine = [r for r in runs if r.get("study") == study and r.get("sweep")]
    if not mine:
        return [], None, []
    sw = mine[0]["sweep"]
    keys = list(sw["axes"])
    mc = _sweep_metric(records, {r["scenario"] for r in mine}, sw.get("metric"))
    vals: dict[str, float | None] = {}
    if mc is not None:
        for r in records:
            if (r["metric"], r["channel"]) == mc:
                vals[r["scenario"]] = r["value"]
    rows: dict[tuple, dict[str, Any]] = {}
    for r in mine:
        p = r["sweep"]
        key = (p.get("variant"), p["index"])
        row = rows.setdefault(key, {"variant": p.get("variant"), "point": p["point"], "sum": 0.0, "n": 0,
                                    "failed": 0})
        v = vals.get(r["scenario"])
        if r.get("failed"):
            row["failed"] += 1
        elif v is not None:
            row["sum"] += v
            row["n"] += 1
    out = []
    for row in rows.values():
        out.append({"variant": row["variant"], "point": row["point"], "n": row["n"], "failed": row["failed"],
                    "value": row["sum"] / row["n"] if row["n"] else None})
    return keys, mc, out


def _sweep_figure(out: Path, study: str, keys: list[str], mc: tuple[str, str], rows: list[dict[str, Any]],
                  log_axes: list[str]) -> Path | None:
    """A metric against one swept value (a line per variant), or a heat map per variant for two."""
    from marinesmc.analysis.plotting import color, pyplot, save

    if len(keys) not in (1, 2) or not any(r["value"] is not None for r in rows):
        return None
    plt = pyplot()
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    label = f"{mc[0]}.{mc[1]}"
    if len(keys) == 1:
        k = keys[0]
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for var in variants:
            pts = sorted((r["point"][k], r["value"]) for r in rows if r["variant"] == var and r["value"] is not None
                         and isinstance(r["point"][k], int | float))
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=color(str(var)), label=str(var))
        if k in log_axes:
            ax.set_xscale("log")
        ax.set_xlabel(k)
        ax.set_ylabel(label)
        ax.legend(loc="best")
    else:
        kx, ky = keys

        def tag(v: Any) -> str:  # a hashable, readable label of any swept value (lists included)
            return f"{v:.3g}" if isinstance(v, float) else json.dumps(v) if isinstance(v, list | dict) else str(v)

        xs = list(dict.fromkeys(tag(r["point"][kx]) for r in rows))
        ys = list(dict.fromkeys(tag(r["point"][ky]) for r in rows))
        fig, axes = plt.subplots(1, len(variants), figsize=(5.5 * len(variants), 4.5), squeeze=False)
        import numpy as np

        for ax, var in zip(axes[0], variants, strict=True):
            z = np.full((len(ys), len(xs)), np.nan)
            for r in rows:
                if r["variant"] == var and r["value"] is not None:
                    z[ys.index(tag(r["point"][ky])), xs.index(tag(r["point"][kx]))] = r["value"]
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
            ax.grid(False)
            ax.set_xticks(range(len(xs)), xs, rotation=45)
            ax.set_yticks(range(len(ys)), ys)
            ax.set_xlabel(kx)
            ax.set_ylabel(ky)
            ax.set_title(str(var))
            fig.colorbar(im, ax=ax, label=label)
    fig.suptitle(f"{study}: {label} over the sweep (mean over each point's runs)")
    return save(fig, out / "figures" / f"sweep_{_safe(study)}.png")


def _sweep_sections(out: Path, records: list[dict[str, Any]], runs: list[dict[str, Any]]) -> list[str]:
    """One section per sweep study: the metric at every point (table) and its figure."""
    studies = list(dict.fromkeys(r["study"] for r in runs if r.get("sweep") and r.get("study")))
    parts: list[str] = []
    for st in studies:
        keys, mc, rows = sweep_table(records, runs, st)
        if not rows:
            continue
        if not parts:
            parts.append('<h2 id="sweeps">Sweeps</h2><p class=small>Grid sweeps of a study\'s <code>[sweep]</code> '
                         "table: the metric at every point, the mean over the point's runs (its Monte Carlo draws, "
                         "if any).</p>")
        asked = next((r["sweep"].get("metric") for r in runs if r.get("study") == st and r.get("sweep")), None)
        label = f"{mc[0]}.{mc[1]}" if mc else (f"sweep_metric {asked}: no such record in these runs" if asked
                                               else "no metric")
        parts.append(f'<h3 id="sweep-{_e(st)}">{_e(st)}</h3><table><tr><th>variant</th>'
                     + "".join(f"<th>{_e(k)}</th>" for k in keys)
                     + f"<th>{_e(label)}</th><th>runs</th><th>failed</th></tr>")
        for r in rows:
            parts.append(f"<tr><td>{_e(r['variant'])}</td>" + "".join(
                f"<td class=num>{_e(_f(r['point'][k]) if isinstance(r['point'][k], int | float) else r['point'][k])}"
                "</td>" for k in keys)
                + f"<td class=num>{_f(r['value'])}</td><td class=num>{r['n']}</td>"
                f"<td class=num>{r['failed']}</td></tr>")
        parts.append("</table>")
        log_axes = next(r["sweep"].get("log_axes", []) for r in runs if r.get("study") == st and r.get("sweep"))
        fig = _sweep_figure(out, st, keys, mc, rows, log_axes) if mc else None
        if fig is not None:
            parts.append(f'<figure><img src="figures/{_e(fig.name)}" alt="{_e(fig.stem)}" loading="eager">'
                         f"<figcaption>{_e(fig.stem)}</figcaption></figure>")
    return parts


def _monte_carlo_section(records: list[dict[str, Any]]) -> list[str]:
    """Statistics of each Monte Carlo study and, per pair of its variants, in how many runs (the same
    draw) the first is below the second."""
    summ = [g for g in summarize(records) if g["metric"] in _MC_HEADLINE]
    if not summ:
        return []
    studies: dict[str, list[dict[str, Any]]] = {}
    for g in summ:
        studies.setdefault(g["group"].rsplit(".", 1)[0], []).append(g)
    parts = ['<h2 id="montecarlo">Monte Carlo studies</h2><p class=small>Each variant runs the same draws (run '
             "i of every variant uses draw i); statistics over runs with a value (missing: failed or undefined). "
             "The draws and seeds are in each run's <code>options.monte_carlo</code>.</p>"]
    order = {m: i for i, m in enumerate(_MC_HEADLINE)}
    for st, gs in studies.items():
        gs.sort(key=lambda g: (order[g["metric"]], g["channel"], g["group"]))
        n = max(g["n"] for g in gs)
        parts.append(f"<h3>{_e(st)} ({n} runs per variant)</h3><table><tr><th>variant</th><th>metric</th>"
                     "<th>channel</th><th>unit</th><th>missing</th><th>mean</th><th>std</th><th>p05</th>"
                     "<th>median</th><th>p95</th></tr>")
        for g in gs:
            parts.append(f"<tr><td>{_e(g['group'].rsplit('.', 1)[-1])}</td><td>{_e(g['metric'])}</td>"
                         f"<td>{_e(g['channel'])}</td><td>{_e(g['unit'])}</td><td class=num>{g['n_missing']}</td>"
                         + "".join(f"<td class=num>{_f(g.get(k))}</td>" for k in ("mean", "std", "p05", "p50", "p95"))
                         + "</tr>")
        parts.append("</table>")
        variants = sorted({g["group"] for g in gs})
        pairs = [(a, b) for i, a in enumerate(variants) for b in variants[i + 1:]]
        if pairs:
            by = {(g["group"], g["metric"], g["channel"]): dict((k, v) for k, v in g["values"]) for g in gs}
            keys = sorted({(g["metric"], g["channel"]) for g in gs}, key=lambda mc: (order[mc[0]], mc[1]))
            parts.append("<table><tr><th>metric</th><th>channel</th>" + "".join(
                f"<th>{_e(a.rsplit('.', 1)[-1])} &lt; {_e(b.rsplit('.', 1)[-1])}</th>" for a, b in pairs) + "</tr>")
            for m, c in keys:
                cells = []
                for a, b in pairs:
                    va, vb = by.get((a, m, c), {}), by.get((b, m, c), {})
                    both = [k for k in va if k in vb and va[k] is not None and vb[k] is not None]
                    ties = sum(va[k] == vb[k] for k in both)
                    cells.append(f"<td class=num>{sum(va[k] < vb[k] for k in both)} of {len(both)}"
                                 + (f" ({ties} ties)" if ties else "") + "</td>")
                parts.append(f"<tr><td>{_e(m)}</td><td>{_e(c)}</td>" + "".join(cells) + "</tr>")
            parts.append("</table>")
    return parts


def render(out: Path) -> Path:
    """Write ``out/index.html`` from the saved results in ``out``; return its path."""
    out = Path(out)
    mpath = out / "metrics.json"
    if not mpath.exists():
        raise ScenarioError("DIR", f"{out} has no metrics.json (run 'marinesmc reproduce --out {out}' first)")
    doc, records, runs, damaged = load_results(out)
    cl = claims(records)
    write_claims(out, cl, records, runs)
    figs = sorted((out / "figures").glob("*.png")) if (out / "figures").is_dir() else []
    parts: list[str] = []
    n_hold = sum(c.holds is True for c in cl)
    n_fail = sum(c.holds is False for c in cl)
    n_nr = sum(c.holds is None for c in cl)
    parts.append(f"<header><h1>marinesmc reproduction report</h1><p>marinesmc {_e(doc.get('package_version'))} · "
                 f"created {_e(doc.get('created', ''))} · {len(runs)} runs · wall time "
                 f"{_f(doc.get('wall_time_s'))} s · machine {_e(doc.get('machine', 'unknown'))} · python "
                 f"{_e(doc.get('python_version', ''))} · numba {_e(doc.get('numba_version', ''))}</p></header><main>")
    mc_link = '<a href="#montecarlo">Monte Carlo</a>' if any(monte_carlo_group(r["scenario"]) for r in runs) \
        else ""
    fault_parts = _faults_section(records)
    fault_link = '<a href="#faults">Faults</a>' if fault_parts else ""
    parts.append("<nav>" + "".join(f'<a href="#{p}">{_e(PAPERS[p][0])}</a>' for p in PAPERS) + mc_link
                 + fault_link + '<a href="#runs">Runs</a></nav>')
    if damaged:
        parts.append('<h2 id="damaged">Damaged or missing inputs</h2><p>These inputs of the report could not be '
                     "used; what depends on them is marked undecided or not run, never decided from them.</p><ul>"
                     + "".join(f"<li>{_e(d)}</li>" for d in damaged) + "</ul>")
    parts.append(f'<h2 id="summary">Summary: every claim</h2><p>{n_hold} hold, {n_fail} do not hold, {n_nr} not run. '
                 "Each claim is decided from our metrics with the spec's defaults (a row that starts with … repeats "
                 "the claim above it under the alternative reading it names); the numbers are in the last column. "
                 "The papers' own tables and figures were made with details the papers do not give (see each "
                 "section's assumptions).</p>")
    parts.append('<table id="claims"><tr><th>paper</th><th>claim</th><th>ours</th><th>robust?</th>'
                 "<th>numbers that decide it</th></tr>")
    for c in cl:
        parts.append(f"<tr><td>{_e(PAPERS[c.paper][0])}</td><td>{_e(c.text)}</td>"
                     f"<td>{_status(c.holds, c.verdict)}</td><td>{_robust_cell(c)}</td><td>{_e(c.evidence)}</td></tr>")
    parts.append("</table>")
    parts.extend(_findings_table(findings(records, runs)))
    cmp_summary, cmp_section = _comparison_parts(records, figs)
    if cmp_summary:
        parts.append('<table id="beyond-summary"><tr><th>study</th><th>what it compares</th><th>measured</th></tr>'
                     + "".join(cmp_summary) + "</table>")
    paper_of = {r["scenario"]: r.get("paper") for r in runs}
    group_of = {r["scenario"]: r.get("study") or r["scenario"] for r in runs}  # a run's study (or itself)
    group_size: dict[str, int] = {}
    for g in group_of.values():
        group_size[g] = group_size.get(g, 0) + 1
    for paper, (title, sub, spec) in PAPERS.items():
        parts.append(f'<section id="{paper}" class="paper"><h2>{_e(title)} — {_e(sub)}</h2>')
        pr = [r for r in runs if r.get("paper") == paper]
        parts.append(f'<p class="small">{len(pr)} runs; equations, parameters and ambiguities from '
                     f"<code>shared/spec/{_e(spec)}</code>.</p>")
        note = _paper_note(paper, records)
        if note:
            parts.append(f'<p class="note">{_e(note)}</p>')
        parts.append("<h3>Claims</h3><table><tr><th>claim</th><th>ours</th><th>robust?</th><th>numbers</th></tr>")
        for c in (c for c in cl if c.paper == paper):
            parts.append(f"<tr><td>{_e(c.text)}</td><td>{_status(c.holds, c.verdict)}</td><td>{_robust_cell(c)}</td>"
                         f"<td>{_e(c.evidence)}</td></tr>")
        parts.append("</table>")
        pv = [r for r in records if r.get("paper_value") is not None and paper_of.get(r["scenario"]) == paper]
        if pv:
            # the paper's own cases first; parameter sweeps (studies of more than 6 runs) folded below
            sweep = [r for r in pv if group_size.get(group_of.get(r["scenario"], r["scenario"]), 0) > 6]
            main = [r for r in pv if r not in sweep]
            head = ("<table><tr><th>scenario</th><th>metric</th><th>channel</th><th>unit</th><th>ours</th>"
                    "<th>paper</th><th>ours / paper</th></tr>")

            def rows(rs):
                out_ = []
                for r in rs:
                    ratio = (r["value"] / r["paper_value"]) if r["value"] is not None and r["paper_value"] else None
                    out_.append(f"<tr><td>{_e(r['scenario'])}</td><td>{_e(r['metric'])}</td>"
                                f"<td>{_e(r['channel'])}</td><td>{_e(r['unit'])}</td>"
                                f"<td class=num>{_f(r['value'])}</td><td class=num>{_f(r['paper_value'])}</td>"
                                f"<td class=num>{_f(ratio)}</td></tr>")
                return "".join(out_)
            parts.append("<h3>Our values beside the paper's</h3>" + head + rows(main) + "</table>")
            if sweep:
                parts.append(f"<details><summary>{len(sweep)} more rows from parameter studies "
                             f"({', '.join(sorted({group_of.get(r['scenario'], '') for r in sweep}))})</summary>"
                             + head + rows(sweep) + "</table></details>")
        elif pr:
            parts.append("<h3>Our values beside the paper's</h3><p>The paper publishes no numbers for these runs "
                         "(figures only); the claims above are comparative.</p>")
        pf = [f for f in figs if f.name.startswith(paper + "_")]
        parts.append("<h3>Figures</h3>")
        if pf:
            for f in pf:
                parts.append(f'<figure><img src="figures/{_e(f.name)}" alt="{_e(f.stem)}" loading="eager">'
                             f"<figcaption>{_e(f.stem)}</figcaption></figure>")
        else:
            parts.append("<p class=notrun>no figures (the paper's scenarios were not run, or ran without "
                         "time series: --no-series)</p>")
        amb = _ambiguities(out, runs, paper)
        parts.append(f"<h3>Assumptions and options</h3><p class=small>A-n: the ambiguity of that number in "
                     f"<code>shared/spec/{_e(spec)}</code> (section 'Ambiguities and our choice'); where runs differ, "
                     "each choice lists its scenarios.</p>")
        if amb:
            parts.append("<table><tr><th>item</th><th>choice</th><th>runs</th></tr>")
            for k in sorted(amb, key=_akey):
                for choice, scs in amb[k].items():
                    who = "all" if len(amb[k]) == 1 else ", ".join(scs)
                    parts.append(f"<tr><td>{_e(k)}</td><td>{_e(choice)}</td><td>{_e(who)}</td></tr>")
            parts.append("</table>")
        parts.append("</section>")
    parts.extend(cmp_section)
    parts.extend(_tuned_section(records))
    parts.extend(_sweep_sections(out, records, runs))
    parts.extend(fault_parts)
    parts.extend(_monte_carlo_section(records))
    parts.append('<h2 id="runs">Runs</h2><details><summary>wall time per scenario</summary><table><tr><th>scenario'
                 "</th><th>paper</th><th>wall time (s)</th><th>file</th><th>status</th></tr>")
    for r in runs:
        st = ("failed (" + ("expected" if r.get("expected_failure") else "UNEXPECTED") + "): " + str(r["failed"])) \
            if r.get("failed") else r.get("_file_state") or "ok"
        parts.append(f"<tr><td>{_e(r['scenario'])}</td><td>{_e(r.get('paper') or '')}</td>"
                     f"<td class=num>{_f(r.get('wall_time_s'))}</td><td>{_e(r.get('file') or '')}</td>"
                     f"<td>{_e(st)}</td></tr>")
    parts.append("</table></details></main>")
    page = ("<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>marinesmc reproduction report</title>"
            f"<style>{_CSS}</style><script>{_CHECK_JS}</script></head><body>" + "".join(parts) + "</body></html>")
    from marinesmc._io import write_text_atomic

    return write_text_atomic(out / "index.html", page)


def _record_problem(r: Any) -> str | None:
    """Why a metric record cannot be used (None: it can)."""
    if not isinstance(r, dict):
        return "not a table"
    for k in ("scenario", "metric", "channel"):
        if not isinstance(r.get(k), str):
            return f"no {k}"
    v = r.get("value")
    if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)):
        return f"value {v!r} is not a number"
    if v is not None and not math.isfinite(v):
        return f"value {v!r} is not finite"
    return None


def _file_state(out: Path, name: Any) -> str | None:
    """None if a run's Parquet file is readable, else what is wrong with it."""
    if not isinstance(name, str) or not name:
        return None
    path = out / name
    if not path.is_file():
        return f"file {name} missing"
    try:
        import pyarrow.parquet as pq

        pq.read_metadata(path)
    except Exception as exc:  # noqa: BLE001 - any damage: name it
        return f"file {name} unreadable ({type(exc).__name__})"
    return None


def load_results(out: Path) -> tuple[dict[str, Any], list[dict[str, Any]], list[dict[str, Any]], list[str]]:
    """(document, usable records, runs, damaged inputs) of ``out/metrics.json``; a file that is not a
    metrics file at all is a ScenarioError (exit 2). A record with a non-finite or non-numeric value is
    dropped and named; a run whose Parquet file is missing or unreadable is marked so."""
    mpath = out / "metrics.json"
    from marinesmc.scenario.load import MAX_FILE_BYTES, read_limited

    text = read_limited(mpath, "DIR", 64 * MAX_FILE_BYTES)
    try:
        doc = json.loads(text, parse_constant=lambda c: {"-Infinity": -math.inf, "Infinity": math.inf}.get(c, math.nan))
    except (json.JSONDecodeError, RecursionError, ValueError) as exc:
        raise ScenarioError("DIR", f"{mpath} is not a marinesmc metrics file: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("records"), list):
        raise ScenarioError("DIR", f"{mpath} is not a marinesmc metrics file (no list of records)")
    damaged: list[str] = []
    records = []
    for i, r in enumerate(doc["records"]):
        why = _record_problem(r)
        if why is None:
            records.append(r)
        else:
            who = f"{r.get('scenario')} {r.get('metric')}.{r.get('channel')}" if isinstance(r, dict) else f"#{i}"
            damaged.append(f"metrics.json record {who}: {why}")
    runs_in = doc.get("runs", [])
    if not isinstance(runs_in, list):
        damaged.append("metrics.json: runs is not a list")
        runs_in = []
    runs = []
    for i, r in enumerate(runs_in):
        if not isinstance(r, dict) or not isinstance(r.get("scenario"), str):
            damaged.append(f"metrics.json run #{i}: not a run entry")
            continue
        r = dict(r)
        src = r.get("fleet") or r["scenario"]
        sp = out / f"{_safe(str(src))}.scenario.json"
        try:
            json.loads(sp.read_text(encoding="utf-8"))["options"]
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
            damaged.append(f"run {r['scenario']}: {sp.name} missing or unreadable (its options are not shown)")
        state = None if r.get("failed") else _file_state(out, r.get("file"))
        if state:
            r["_file_state"] = state
            damaged.append(f"run {r['scenario']}: {state}")
        runs.append(r)
    return doc, records, runs, damaged


def write_claims(out: Path, cl: list[Claim], records: list[dict[str, Any]],
                 runs: list[dict[str, Any]]) -> Path:
    """``out/claims.json``: every claim (paper, text, verdict, evidence and the numbers that decide it) and
    the comparisons beyond the papers."""
    from marinesmc._io import write_text_atomic
    from marinesmc._version import __version__

    doc = {"package_version": __version__, "claims": claims_json(records, cl),
           "findings": [{**{k: getattr(f, k) for k in Finding.__dataclass_fields__}, "ratio": f.ratio}
                        for f in findings(records, runs)],
           "comparisons": [{"study": st, "what": what,
                            "rows": [{"controller": lab, **{f"{m}.{c}": v for (m, c, _), v in
                                                            zip(head, vals, strict=True)}}
                                     for lab, vals in _comparison_rows(records, st, head)]}
                           for st, what, head in COMPARISONS if _comparison_rows(records, st, head)],
           "tuned_comparisons": tuned_verdicts(records)}
    return write_text_atomic(out / "claims.json", json.dumps(doc, indent=1, allow_nan=False))


def claims_json(records: list[dict[str, Any]], cl: list[Claim] | None = None) -> list[dict[str, Any]]:
    """The claims as plain data (for metrics consumers and tests)."""
    return [{"paper": c.paper, "claim": c.text, "verdict": c.verdict, "holds": c.holds, "evidence": c.evidence,
             "robustness": c.robustness if c.holds is not None else None, "robustness_detail": c.robustness_detail,
             "numbers": [{"scenario": sc, "metric": m, "channel": ch, "value": v} for sc, m, ch, v in c.numbers]}
            for c in (claims(records) if cl is None else cl)]

