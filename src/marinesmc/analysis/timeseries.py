"""Time-series panels of one or more runs, the same for ``marinesmc plot`` and the report: pose against
reference, tracking errors, commanded / deliverable / applied input, per-thruster commands, disturbance
estimates against the truth; fault events as bands on the time axis.

A :class:`Panel` holds the lines of one axis, all in one unit (earth-frame NED pose in m and rad, body
velocities in m/s and rad/s, inputs in the plant's input units, thruster commands normalised to [-1, 1]).
:func:`run_panels` builds them from Results; :func:`draw_png` renders them with matplotlib (PNG, SVG or PDF by
the file's suffix), :func:`draw_html` as one offline page with bokeh (``pip install 'marinesmc[plot]'``;
the page embeds bokeh's scripts, so it opens without a network).
"""

from __future__ import annotations

import fnmatch
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from marinesmc.analysis.plotting import PLOT_SAMPLES, plot_step
from marinesmc.errors import ScenarioError
from marinesmc.sim.result import Result

#: the default panels, in order: (key, title, quantity on the y axis)
PANELS = (("pose", "pose against reference", "pose"), ("error", "tracking error", "error"),
          ("input", "input: commanded, deliverable, applied", "input"),
          ("thrusters", "thruster commands (normalised)", "command"),
          ("disturbance", "disturbance: estimate against truth", "disturbance"))

#: line styles of the runs (first run solid); a reference is dashed
RUN_STYLES = ("-", "-.", ":", (0, (5, 1, 1, 1)))

#: colours of the channels of a panel (matplotlib's tab10)
CHANNEL_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                  "#bcbd22", "#17becf")


@dataclass
class Line:
    """One line of a panel: its label, time (s), values (in the panel's unit), colour and style."""

    label: str
    t: np.ndarray
    y: np.ndarray
    color: str
    style: Any = "-"
    width: float = 1.0


@dataclass
class Panel:
    """One axis: a title, the unit of every line on it (the y axis label says it) and its lines."""

    title: str
    unit: str
    lines: list[Line] = field(default_factory=list)
    #: what the y axis shows, in a word or two (the axis label is this and the unit)
    quantity: str = "value"

    @property
    def ylabel(self) -> str:
        """The y axis label: the quantity and the unit in brackets."""
        return f"{self.quantity} [{self.unit or '1'}]"


def fault_bands(res: Result) -> list[tuple[str, float, float]]:
    """(fault name, start, end) in s of every interval in which a fault of ``res`` was active."""
    out = []
    for name, flag in res.faults.items():
        f = np.asarray(flag, dtype=np.int8)
        if not f.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate(([0], f, [0]))))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            t0 = float(res.t[a])
            t1 = float(res.t[b - 1] if b >= len(res.t) else res.t[b])
            out.append((name, t0, t1))
    return out


def _by_unit(units: Sequence[str]) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = {}
    for j, u in enumerate(units):
        groups.setdefault(u, []).append(j)
    return groups


def _panels_of(key: str, title: str, quantity: str, runs: Mapping[str, Result]) -> list[Panel]:
    """The default panels of one kind over every run (one Panel per unit among their channels)."""
    first = next(iter(runs.values()))
    units = first.column_units()
    out: list[Panel] = []
    if key in ("pose", "error"):
        names, us = first.dof, first.dof_units
    elif key == "input":
        names, us = first.inputs, first.input_units
    elif key == "disturbance":
        if all((r.disturbance is None or not np.any(r.disturbance)) and r.disturbance_estimate is None
               for r in runs.values()):  # nothing to see: no estimate and no disturbance
            return []
        names = first.dof
        us = tuple(units.get(f"disturbance.{n}", "") for n in names)
    else:  # thrusters
        thr = [k for k in first.internals if k.startswith("thruster.u.")]
        if not thr:
            return []
        p = Panel(title, "1", quantity=quantity)
        for j, k in enumerate(thr):
            c = CHANNEL_COLORS[j % len(CHANNEL_COLORS)]
            for i, (lab, r) in enumerate(runs.items()):
                if k in r.internals:
                    p.lines.append(Line(_label(k.rsplit(".", 1)[-1], lab, runs), r.t, r.internals[k], c,
                                        RUN_STYLES[i % len(RUN_STYLES)]))
        return [p]
    for unit, idx in _by_unit(us).items():
        p = Panel(f"{title} ({', '.join(names[j] for j in idx)})", unit, quantity=quantity)
        for jj, j in enumerate(idx):
            c = CHANNEL_COLORS[jj % len(CHANNEL_COLORS)]
            for i, (lab, r) in enumerate(runs.items()):
                st = RUN_STYLES[i % len(RUN_STYLES)]
                n = names[j]
                if key == "pose":
                    if i == 0:
                        p.lines.append(Line(f"{n} reference", r.t, r.eta_ref[:, j], c, "--", 0.8))
                    p.lines.append(Line(_label(n, lab, runs), r.t, r.eta[:, j], c, st))
                elif key == "error":
                    p.lines.append(Line(_label(n, lab, runs), r.t, r.error()[:, j], c, st))
                elif key == "input":
                    p.lines.append(Line(_label(f"{n} commanded", lab, runs), r.t, r.tau_cmd[:, j], c, st, 0.8))
                    if r.tau_deliverable is not None and not np.array_equal(r.tau_deliverable[:, j],
                                                                            r.tau_cmd[:, j]):
                        p.lines.append(Line(_label(f"{n} deliverable", lab, runs), r.t, r.tau_deliverable[:, j],
                                            c, ":", 1.2))
                    if not np.array_equal(r.tau_applied[:, j], r.tau_cmd[:, j]):
                        p.lines.append(Line(_label(f"{n} applied", lab, runs), r.t, r.tau_applied[:, j], c,
                                            "--", 1.0))
                else:  # disturbance
                    if r.disturbance is not None and i == 0:
                        p.lines.append(Line(f"{n} true", r.t, r.disturbance[:, j], c, "--", 0.8))
                    if r.disturbance_estimate is not None:
                        p.lines.append(Line(_label(f"{n} estimate", lab, runs), r.t,
                                            r.disturbance_estimate[:, j], c, st))
        if p.lines:
            out.append(p)
    return out


def _label(name: str, run: str, runs: Mapping[str, Result]) -> str:
    return name if len(runs) == 1 else f"{name} ({run})"


def run_panels(runs: Mapping[str, Result], signals: Sequence[str] | None = None) -> list[Panel]:
    """The panels of ``runs`` (label -> Result; the first run's reference and truth are drawn once): the
    default panels (:data:`PANELS`, those the runs have), or with ``signals`` the columns whose names match one
    of these shell-style patterns (e.g. ``eta.*``, ``internals.thruster.u.*``), one panel per column group and
    unit. A pattern that matches no column of the first run is a ScenarioError naming the columns there are."""
    if not runs:
        raise ScenarioError("RESULT", "give at least one result")
    if not signals:
        return [p for key, title, q in PANELS for p in _panels_of(key, title, q, runs)]
    first = next(iter(runs.values()))
    cols = [(n, u) for n, u, _ in first.columns() if n != "t"]
    chosen: list[tuple[str, str]] = []
    for pat in signals:
        hit = [c for c in cols if fnmatch.fnmatchcase(c[0], pat)]
        if not hit:
            groups = sorted({n.rsplit(".", 1)[0] + ".*" for n, _ in cols})
            raise ScenarioError("--signals", f"{pat!r} matches no column; the result has {', '.join(groups)}")
        chosen.extend(c for c in hit if c not in chosen)
    panels: dict[tuple[str, str], Panel] = {}
    for name, unit in chosen:
        group = name.rsplit(".", 1)[0]
        p = panels.setdefault((group, unit), Panel(group, unit, quantity=group.rsplit(".", 1)[-1]))
        c = CHANNEL_COLORS[sum(1 for ln in p.lines if ln.style == RUN_STYLES[0]) % len(CHANNEL_COLORS)]
        for i, (lab, r) in enumerate(runs.items()):
            data = {n: a for n, _, a in r.columns()}
            if name in data:
                p.lines.append(Line(_label(name.rsplit(".", 1)[-1], lab, runs), r.t, np.asarray(data[name], float),
                                    c, RUN_STYLES[i % len(RUN_STYLES)]))
    return list(panels.values())


def _thin(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = slice(None, None, plot_step(len(t), PLOT_SAMPLES))
    return t[s], y[s]


#: the fixed layout of the stacked panels (inches): the margins leave room for the tick and axis labels, the
#: titles and the legends beside the axes, and the written PNG is cut to what is drawn (plotting.save), so the
#: room a figure does not use is not in the file. A layout engine would measure every label first: 60 % of the
#: figure's cost.
_LEFT, _AXES_W, _RIGHT, _PANEL_H, _GAP, _TOP, _BOTTOM = 1.3, 7.0, 3.4, 1.7, 0.4, 0.8, 0.6


def _figure(plt: Any, panels: Sequence[Panel], title: str, bands: Sequence[tuple[str, float, float]]) -> Any:
    """A matplotlib figure of ``panels`` one above the other on a shared time axis, ``bands`` shaded."""
    n = max(1, len(panels))
    w = _LEFT + _AXES_W + _RIGHT
    h = _TOP + n * _PANEL_H + (n - 1) * _GAP + _BOTTOM
    fig, axes = plt.subplots(n, 1, figsize=(w, h), sharex=True, squeeze=False)
    fig.subplots_adjust(left=_LEFT / w, right=(_LEFT + _AXES_W) / w, top=1.0 - _TOP / h, bottom=_BOTTOM / h,
                        hspace=_GAP / _PANEL_H)
    names = list(dict.fromkeys(b[0] for b in bands))
    for ax, p in zip(axes[:, 0], panels, strict=False):
        ax.set_title(p.title, loc="left", fontsize=8)
        for ln in p.lines:
            tt, yy = _thin(ln.t, ln.y)
            ax.plot(tt, yy, color=ln.color, ls=ln.style, lw=ln.width, label=ln.label)
        for name, t0, t1 in bands:
            ax.axvspan(t0, t1, color=_band_color(names, name), alpha=0.15, lw=0)
        ax.set_ylabel(p.ylabel)
        if len(p.lines) <= 24:
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7, frameon=False)
    axes[-1, 0].set_xlabel("time [s]")
    sub = ("; faults shaded: " + ", ".join(names)) if names else ""
    fig.suptitle(f"{title}{sub}", x=(_LEFT + 0.5 * _AXES_W) / w, y=1.0 - 0.25 / h, va="top")
    return fig


def _band_color(names: list[str], name: str) -> str:
    return CHANNEL_COLORS[-1 - names.index(name) % 4]


def draw_png(panels: Sequence[Panel], path: str | Path, title: str,
             bands: Sequence[tuple[str, float, float]] = ()) -> Path:
    """Render ``panels`` one above the other on a shared time axis (s) with matplotlib, fault ``bands`` (name,
    start, end in s) shaded on every axis; write ``path`` (PNG, SVG or PDF by its suffix) and return it."""
    from marinesmc.analysis.plotting import pyplot, save

    return save(_figure(pyplot(), panels, title, bands), Path(path))


def draw_html(panels: Sequence[Panel], path: str | Path, title: str,
              bands: Sequence[tuple[str, float, float]] = ()) -> Path:
    """Render ``panels`` as one interactive offline HTML page with bokeh (linked time axes, zoom, hover; its
    scripts embedded, none fetched), fault ``bands`` shaded; write ``path`` and return it."""
    try:
        from bokeh.embed import file_html
        from bokeh.layouts import column
        from bokeh.models import BoxAnnotation, HoverTool, Legend
        from bokeh.plotting import figure
        from bokeh.resources import INLINE
    except ImportError:
        raise ScenarioError("--out", "an .html plot needs bokeh: pip install 'marinesmc[plot]'") from None
    dash = {"-": "solid", "--": "dashed", ":": "dotted", "-.": "dashdot"}
    figs: list[Any] = []
    names = list(dict.fromkeys(b[0] for b in bands))
    for i, p in enumerate(panels):
        kw = {"x_range": figs[0].x_range} if figs else {}
        f = figure(height=230, sizing_mode="stretch_width", title=p.title if i else f"{title} — {p.title}",
                   x_axis_label="time [s]", y_axis_label=p.ylabel, tools="pan,box_zoom,wheel_zoom,reset,save", **kw)
        items = []
        for ln in p.lines:
            tt, yy = _thin(ln.t, ln.y)
            r = f.line(tt, yy, color=ln.color, line_width=ln.width,
                       line_dash=dash.get(ln.style, "dashdot") if isinstance(ln.style, str) else "dotdash")
            items.append((ln.label, [r]))
        for name, t0, t1 in bands:
            f.add_layout(BoxAnnotation(left=t0, right=t1, fill_alpha=0.12,
                                       fill_color=_band_color(names, name)))
        f.add_tools(HoverTool(tooltips=[("t", "$x{0.000} s"), ("value", f"$y{{0.0000}} {p.unit}")]))
        if len(items) <= 30:
            leg = Legend(items=items, click_policy="hide", label_text_font_size="8pt")
            f.add_layout(leg, "right")
        figs.append(f)
    page = file_html(column(*figs, sizing_mode="stretch_width"), INLINE, title)
    from marinesmc._io import write_text_atomic

    return write_text_atomic(Path(path), page)


#: what ``marinesmc plot`` writes, by the suffix of --out
PLOT_FORMATS = (".png", ".svg", ".pdf", ".html")


def has_display() -> bool:
    """Whether a window can open here (an X11 or Wayland display, or macOS / Windows)."""
    import os
    import sys

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform in ("darwin",
                                                                                                   "win32")


def plot_results(paths: Sequence[str | Path], signals: Sequence[str] | None = None,
                 vs: Sequence[str | Path] = (), out: str | Path | None = None, show: bool | None = None) -> Path | None:
    """``marinesmc plot``: draw the runs of the result files ``paths`` (and ``vs``, overlaid in other line
    styles) with :func:`run_panels` and the first run's fault bands. ``out`` by its suffix (PNG, SVG, PDF, or
    HTML: an interactive offline page); without ``out``, a window where a display exists (``show``: None
    asks :func:`has_display`), else ``<first result>.png`` beside it. Returns the file written (None: a
    window was shown). Every input and ``out`` are checked before anything is drawn."""
    from marinesmc._io import check_output
    from marinesmc.sim.result import load_result

    if out is not None:
        out = Path(out)
        if out.suffix.lower() not in PLOT_FORMATS:
            raise ScenarioError("--out", f"{out.name}: give a file ending in {', '.join(PLOT_FORMATS)}")
    files = [Path(p) for p in paths] + [Path(p) for p in vs]
    if not paths:
        raise ScenarioError("RESULT", "give at least one result Parquet file")
    runs: dict[str, Result] = {}
    for i, p in enumerate(files):
        res = load_result(p, "RESULT" if i < len(paths) else "--vs")
        runs[p.stem if p.stem not in runs else str(p)] = res
    if show is None:
        show = out is None and has_display()
    if out is None and not show:
        out = files[0].with_suffix(".png")
    if out is not None:
        check_output(out)
    panels = run_panels(runs, signals)
    first = next(iter(runs.values()))
    title = " vs ".join(runs)
    bands = fault_bands(first)
    if out is None:
        _show(panels, title, bands)
        return None
    if out.suffix.lower() == ".html":
        return draw_html(panels, out, title, bands)
    return draw_png(panels, out, title, bands)


def _show(panels: Sequence[Panel], title: str, bands: Sequence[tuple[str, float, float]]) -> None:
    """Draw in a window with the backend matplotlib picks for this display."""
    import matplotlib.pyplot as plt

    _figure(plt, panels, title, bands)
    plt.show()
