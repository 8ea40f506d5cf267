"""Metrics per channel, as flat records for ``metrics.json``.

Record contract (stable, read by the report, the tests and users)::

    {"scenario": str, "controller": str, "metric": str, "channel": str,
     "value": float | None, "unit": str, "paper_value": float | None}

``value`` is None only where a metric is undefined for the run (e.g. a settling time when the
error never settles); it is never NaN. Errors are ``eta_ref - eta`` with angles wrapped to
(-pi, pi], computed over the logged samples.

Metrics
-------
overshoot      step references only: 100 * max_t(sgn(D) (eta - r_f)) / |D|, D = r_f - eta(0),
               r_f the final reference (Zhou & Mu 2024 eq. 49 with eta(0) = 0), %.
mae, rmse      mean |e| and root-mean-square e over all samples (Zhou eq. 50-51).
ss_mae, ss_rmse the same over the steady-state window (default: second half of the run).
max_abs_error  max |e|.
settling_time  first time after which |e| stays within the band: settling_band*|D| for steps,
               settling_tolerance otherwise (s).
error_norm     Euclidean norm sqrt(sum_i sum_k e_ik^2) over the metric channels, not normalised
               (Tugal et al. 2022, Table II), channel "all".
control_energy integral of tau_applied^2 dt per input channel.
chattering     total variation of tau_cmd per second, sum_k |tau_k - tau_{k-1}| / T, per input.
max_abs_input  peak |tau_applied| per input channel (e.g. the peak flap deflection).
control_effort sum over samples of ||tau_cmd||^2 (Tugal et al. 2022), channel "all".
saturation_fraction  with thrusters: fraction of samples in which any thruster's normalised
               command exceeded 1 (channel "all").

With ``metrics.angle_unit = "deg"`` angle-valued quantities (errors of angle DOFs, inputs in rad)
are reported in degrees; inside the package everything stays in radians.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .result import Result


def _finite_or_none(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def settling_time(t: np.ndarray, err: np.ndarray, band: float) -> float | None:
    """First time after which |err| <= band for the rest of the record (None if never)."""
    outside = np.nonzero(np.abs(err) > band)[0]
    if len(outside) == 0:
        return float(t[0])
    last = outside[-1]
    if last == len(t) - 1:
        return None
    return float(t[last + 1])


def overshoot(eta: np.ndarray, r_final: float) -> float | None:
    d = r_final - eta[0]
    if abs(d) < 1e-12:
        return None
    return float(100.0 * np.max(np.sign(d) * (eta - r_final)) / abs(d))


def compute_metrics(res: Result, controller: str | None = None) -> list[dict[str, Any]]:
    """All metric records of one result."""
    sc = res.provenance.get("scenario", {})
    name = sc.get("name", "")
    ctrl = controller or sc.get("options", {}).get("controller_label") or sc.get("controller", {}).get("kind", "")
    mspec = sc.get("metrics", {}) or {}
    paper = sc.get("paper_values", {}) or {}
    channels = mspec.get("channels") or list(res.dof)
    t = res.t
    T = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    dt_log = float(t[1] - t[0]) if len(t) > 1 else 0.0
    e = res.error()
    win = mspec.get("steady_state_window") or [t[0] + 0.5 * T, t[-1]]
    wmask = (t >= win[0]) & (t <= win[1])
    is_step = sc.get("reference", {}).get("kind") in ("step", "constant")
    deg = mspec.get("angle_unit", "rad") == "deg"
    recs: list[dict[str, Any]] = []

    def add(metric: str, channel: str, value: float | None, unit: str) -> None:
        pv = paper.get(f"{metric}.{channel}")
        recs.append({"scenario": name, "controller": ctrl, "metric": metric, "channel": channel,
                     "value": None if value is None else _finite_or_none(value), "unit": unit,
                     "paper_value": None if pv is None else float(pv)})

    sq_total = 0.0
    for ch in channels:
        i = res.dof.index(ch)
        unit = res.dof_units[i]
        ei = e[:, i]
        sq_total += float(np.sum(ei * ei))
        if deg and unit == "rad":
            ei = np.degrees(ei)
            unit = "deg"
        if is_step:
            add("overshoot", ch, overshoot(res.eta[:, i], float(res.eta_ref[-1, i])), "%")
        add("mae", ch, float(np.mean(np.abs(ei))), unit)
        add("rmse", ch, float(np.sqrt(np.mean(ei * ei))), unit)
        if np.any(wmask):
            add("ss_mae", ch, float(np.mean(np.abs(ei[wmask]))), unit)
            add("ss_rmse", ch, float(np.sqrt(np.mean(ei[wmask] ** 2))), unit)
        add("max_abs_error", ch, float(np.max(np.abs(ei))), unit)
        if is_step:
            d = float(res.eta_ref[-1, i] - res.eta[0, i])
            band = mspec.get("settling_band", 0.02) * abs(d) if abs(d) > 1e-12 else mspec.get(
                "settling_tolerance", 0.05)
        else:
            band = mspec.get("settling_tolerance", 0.05)
        add("settling_time", ch, settling_time(t, ei, band), "s")
    add("error_norm", "all", math.sqrt(sq_total), "mixed (m, rad)")
    for j, ch in enumerate(res.inputs):
        unit = res.input_units[j]
        u = res.tau_applied[:, j]
        uc = res.tau_cmd[:, j]
        if deg and unit == "rad":
            u, uc, unit = np.degrees(u), np.degrees(uc), "deg"
        add("control_energy", ch, float(np.sum(u * u) * dt_log), f"({unit})^2*s")
        tv = float(np.sum(np.abs(np.diff(uc)))) / T if T > 0 else 0.0
        add("chattering", ch, tv, f"{unit}/s")
        add("max_abs_input", ch, float(np.max(np.abs(u))), unit)
    add("control_effort", "all", float(np.sum(res.tau_cmd ** 2)), "(input units)^2")
    thr = [v for k, v in res.internals.items() if k.startswith("thruster.u.")]
    if thr:
        add("saturation_fraction", "all", float(np.mean(np.max(np.abs(np.column_stack(thr)), axis=1) > 1.0)), "1")
    return recs


def write_metrics(path: str | Path, records: list[dict[str, Any]], extra: dict[str, Any] | None = None) -> Path:
    """Write ``{"records": [...]}`` (plus metadata) to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"records": records, "package_version": __version__}
    doc.update(extra or {})
    path.write_text(json.dumps(doc, indent=1, allow_nan=False), encoding="utf-8")
    return path


def read_metrics(path: str | Path) -> list[dict[str, Any]]:
    return json.loads(Path(path).read_text(encoding="utf-8"))["records"]
