"""Figures of the studies beyond the papers (no paper draws them): ``FIGURES[study](results, outdir)``.

Each function takes the study's results by run name (a mapping that reads each Parquet file on first
use) and the figure folder. It writes PNG files named ``beyond_<study>_<what>.png``, which the report
shows under that study's comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

#: (variant, label, colour, line style) of the otter-los runs
_OTTER_RUNS = (("pid-ilos", "PID, ILOS", "#2ca02c", "-"), ("smc-ilos", "SMC, ILOS", "#1f77b4", "-"),
               ("pid-los", "PID, LOS", "#2ca02c", ":"), ("smc-los", "SMC, LOS", "#1f77b4", ":"))


def otter_los(results: Mapping[str, Any], outdir: Path) -> list[Path]:
    """The lawn-mower paths of the four otter-los runs over the waypoints, and their cross-track errors."""
    from marinesmc.analysis.plotting import decimate, pyplot, save

    runs = [(lab, col, ls, results[f"otter-los.{v}"]) for v, lab, col, ls in _OTTER_RUNS
            if f"otter-los.{v}" in results]
    if not runs:
        return []
    plt = pyplot()
    sc = runs[0][3].provenance.get("scenario", {})
    g = sc.get("guidance") or {}
    wp = g.get("waypoints") or []
    cur = (sc.get("environment") or {}).get("current") or [0.0, 0.0, 0.0]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 9), gridspec_kw={"height_ratios": [1.1, 1]})
    # the legs run north-south: north to the right, east up (a map turned a quarter turn clockwise)
    if wp:
        ax.plot([p[0] for p in wp], [p[1] for p in wp], "k--", lw=1.0, marker="o", ms=3, label="path (waypoints)")
    for lab, col, ls, r in runs:
        sl = decimate(r.t)
        ax.plot(r.eta[sl, 0], r.eta[sl, 1], color=col, ls=ls, lw=1.1, label=lab)
        ax2.plot(r.t[sl], r.internals["guidance.cross_track"][sl], color=col, ls=ls, lw=1.0, label=lab)
    speed = math.hypot(cur[0], cur[1])
    if speed > 0 and wp:
        xs = [p[0] for p in wp]
        ys = [p[1] for p in wp]
        x0, y0 = min(xs) - 12.0, min(ys) + 0.5 * (max(ys) - min(ys)) - 5.0
        ax.annotate("", xy=(x0 + 10 * cur[0] / speed, y0 + 10 * cur[1] / speed), xytext=(x0, y0),
                    arrowprops={"arrowstyle": "->", "color": "#555555"})
        ax.text(x0 + 1.5, y0 + 2, f"current {speed:g} m/s", color="#555555", fontsize=8)
    ax.set_xlabel("x north (m)")
    ax.set_ylabel("y east (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("paths (north to the right, east up)")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("cross-track error y_e (m)")
    ax2.set_title("cross-track error (it jumps where the next leg begins)")
    fig.suptitle("otter-los: Otter USV, lawn-mower path in a cross current; ILOS or LOS, PID or fast-reaching-law SMC")
    return [save(fig, Path(outdir) / "beyond_otter-los_paths.png")]


FIGURES: dict[str, Callable[[Mapping[str, Any], Path], list[Path]]] = {"otter-los": otter_los}
