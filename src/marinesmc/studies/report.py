"""The reproduction report: one offline HTML page (``DIR/index.html``) built from saved results.

Inputs, all written by ``marinesmc reproduce`` into DIR: ``metrics.json`` (metric records and run
metadata), ``<scenario>.scenario.json`` (the resolved scenarios, with every option and ambiguity
choice) and ``figures/*.png``. Nothing is simulated here, so ``marinesmc report DIR`` rebuilds
the page in about a second. The page has no scripts or styles from outside (it works from
file://); a small inline script only marks, for the browser test, whether every image loaded.

Sections: a summary table of every claim of every paper (holds / does not hold / not run, with the
numbers that decide it), then per paper its claims, a table of our values beside the published
ones with the ratio, the figures, the assumptions and options of the runs (each ambiguity with
its number A-n on the paper's reproduction page, ``docs/reproductions/<paper>.md``) and the run
metadata (package version, date, machine, wall time per scenario).
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Any

from marinesmc.analysis.metrics import monte_carlo_group, summarize
from marinesmc.errors import ScenarioError
from marinesmc.studies.claims import claims, claims_json
from marinesmc.studies.comparisons import (
    COMPARISONS,
    FAULT_HEADLINE,
    FAULT_STUDIES,
    LEADERBOARD,
    SCENARIOS_GROUP,
    Finding,
    actuator_flags,
    comparison_rows,
    fault_cases,
    fault_value,
    findings,
    representative,
    run_figure,
    run_figure_name,
    study_groups,
    study_rows,
    sweep_table,
    tuned_verdicts,
)
from marinesmc.studies.evidence import Claim, Index, fmt
from marinesmc.studies.papers import PAPERS

# ------------------------------------------------------------------------------------- HTML
CSS = """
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


def esc(s: Any) -> str:
    """``s`` as text, HTML-escaped."""
    return html.escape(str(s))


def _paper_note(paper: str, records: list[dict[str, Any]]) -> str:
    """A measured explanation for a paper's section, built from the records (empty where they are missing)."""
    if paper != "tan2025":
        return ""
    ix = Index(records)
    m = "ss_position_rmse"
    v = {k: ix.get(sc, m, "xy") for k, sc in (
        ("a1", "tan2025-s1.afonftsmc"), ("n1", "tan2025-s1.ntsmc"), ("a2", "tan2025-s2.afonftsmc"),
        ("n2", "tan2025-s2.ntsmc"), ("w10", "tan2025-memory.window-10s"), ("w1", "tan2025-memory.window-1s"),
        ("nn", "tan2025-s2.afonftsmc-no-nldo"))}
    if any(x is None for x in v.values()):
        return ""
    return (f"Why NTSMC beats AFONFTSMC on S2 but not on S1 (steady-state position RMSE, measured): AFONFTSMC "
            f"with the spec's full fractional memory (A-6) sits at the same floor on both paths, {fmt(v['a1'])} m "
            f"(S1) and {fmt(v['a2'])} m (S2); what changes is NTSMC, {fmt(v['n1'])} m on S1 against {fmt(v['n2'])} m "
            f"on S2. The floor is the memory's: on S2 a 1 s window gives {fmt(v['w1'])} m and a 10 s window a limit "
            f"cycle of {fmt(v['w10'])} m (tan2025-memory); without the NLDO it is {fmt(v['nn'])} m. No window is "
            "picked here to change the verdict.")


def _robust_cell(c: Claim) -> str:
    if c.holds is None:
        return "—"
    return esc(c.robustness) + (f'<br><span class="small">{esc(c.robustness_detail)}</span>'
                               if c.robustness_detail else "")


def _status(h: bool | None, verdict: str = "not run") -> str:
    if h is None:
        return f'<span class="notrun">{esc(verdict)}</span>'
    return '<span class="holds">holds</span>' if h else '<span class="fails">does not hold</span>'


def _fmt_option(v: Any) -> str:
    if isinstance(v, dict):
        return "; ".join(f"{k} = {_fmt_option(x)}" for k, x in v.items())
    if isinstance(v, float):
        return fmt(v)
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


def _comparison_parts(records: list[dict[str, Any]], figs: list[Path] | None = None
                      ) -> tuple[list[str], list[str]]:
    """(summary rows, section) of the comparisons beyond the papers whose runs are in ``records``; a study's
    figures (``beyond_<study>_*.png`` among ``figs``) follow its table."""
    summary: list[str] = []
    section: list[str] = []
    for study, what, headline in COMPARISONS:
        rows = comparison_rows(records, study, headline)
        if not rows:
            continue
        best = []
        for j in range(len(headline)):
            have = [(v[j], lab) for lab, v in rows if v[j] is not None]
            best.append(min(have)[1] if have else None)
        summary.append(f"<tr><td>{esc(study)}</td><td>{esc(what)}</td><td>" + "; ".join(
            f"{esc(head)}: lowest {esc(b)} (" + ", ".join(f"{esc(lab)} {fmt(v[j])}" for lab, v in rows) + ")"
            for j, ((_, _, head), b) in enumerate(zip(headline, best, strict=True)) if b is not None)
            + "</td></tr>")
        section.append(f'<h3 id="cmp-{esc(study)}">{esc(study)}</h3><p>{esc(what)}. Lowest value of each column in '
                       "bold.</p><table><tr><th>controller</th>"
                       + "".join(f"<th>{esc(h)}</th>" for _, _, h in headline) + "</tr>")
        for lab, v in rows:
            section.append(f"<tr><td>{esc(lab)}</td>" + "".join(
                f"<td class=num>{'<b>' if best[j] == lab else ''}{fmt(x)}{'</b>' if best[j] == lab else ''}</td>"
                for j, x in enumerate(v)) + "</tr>")
        section.append("</table>")
        for f in (f for f in figs or [] if f.name.startswith(f"beyond_{study}_")):
            section.append(f'<figure><img src="figures/{esc(f.name)}" alt="{esc(f.stem)}" loading="eager">'
                           f"<figcaption>{esc(f.stem)}</figcaption></figure>")
    if section:
        section.insert(0, '<h2 id="beyond">Comparisons beyond the papers</h2><p class=small>Studies that no paper '
                          "publishes; measured values only, no verdict.</p>")
    return summary, section


def _findings_digest(fs: list[Finding]) -> str:
    """One line per study: how many rows, and its largest (the other's best ratio)."""
    best: dict[str, tuple[Finding, int]] = {}
    for f in fs:
        b, n = best.get(f.study, (f, 0))
        best[f.study] = (f if f.ratio > b.ratio else b, n + 1)
    items = []
    for st, (f, n) in sorted(best.items(), key=lambda kv: -kv[1][0].ratio):
        items.append(f"<li>{esc(st)}: {n} row{'s' if n > 1 else ''}; largest {esc(f.metric)}.{esc(f.channel)}"
                     f"{' (' + esc(f.condition) + ')' if f.condition else ''}: {esc(f.proposed.split('.', 1)[-1])} "
                     f"{fmt(f.proposed_value)} against {esc(f.other.split('.', 1)[-1])} {fmt(f.other_value)} "
                     f"({fmt(f.ratio)}×)</li>")
    return '<ul id="findings-digest">' + "".join(items) + "</ul>"


def _findings_table(fs: list[Finding]) -> list[str]:
    if not fs:
        return []
    rows = "".join(
        f"<tr><td>{esc(f.study)}</td><td>{esc(f.condition)}</td><td>{esc(f.metric)}</td><td>{esc(f.channel)}</td>"
        f"<td>{esc(f.proposed.split('.', 1)[-1])}</td><td class=num>{fmt(f.proposed_value)}</td>"
        f"<td>{esc(f.other.split('.', 1)[-1])}{' (reading)' if f.kind == 'reading' else ''}</td>"
        f"<td class=num>{fmt(f.other_value)}</td><td class=num>{fmt(f.ratio)}</td></tr>" for f in fs)
    return ['<h2 id="findings">Findings beyond the papers\' claims</h2><p>Every headline metric (RMS position or '
            "tracking error, error norm, chattering summed over the DOFs, effort) for which a baseline beats the "
            "paper's proposed controller by 10 % or more (and, for errors, by at least 1 mm or 1 mrad) under the "
            "same condition, or another reading of the spec "
            "beats the spec's own (marked reading); computed from the metric records. Ratio: proposed / other."
            "</p>" + _findings_digest(fs) + f"<details{' open' if len(fs) <= 30 else ''}><summary>all {len(fs)} rows, "
            f"{len({f.study for f in fs})} studies</summary>" + '<table id="findings-table"><tr><th>study'
            "</th><th>condition</th><th>metric</th><th>channel</th><th>proposed</th><th>value</th><th>better</th>"
            "<th>value</th><th>ratio</th></tr>" + rows + "</table></details>"]


def _flags_section(flags: list[dict[str, Any]]) -> list[str]:
    """The runs whose thrusters saturate on more than metrics.saturation_flag of the samples, or whose observer
    chatters in a DOF that nothing disturbs: findings, not numbers left in a table."""
    if not flags:
        return []
    rows = []
    for f in flags:
        sat = "" if f["saturation"] is None else f"{100 * f['saturation']:.0f} % of samples"
        chat = ", ".join(f"{d}: ±{fmt(a)}" for d, a in f["chatter"].items())
        rows.append(f"<tr><td>{esc(f['scenario'])}</td><td>{esc(f['controller'])}</td><td>{esc(sat)}</td>"
                    f"<td>{esc(chat)}</td></tr>")
    return ['<h2 id="flags">Saturation and chattering observers</h2><p class=small>Runs whose thrusters are at or '
            "beyond their range on more of the samples than their scenario's <code>metrics.saturation_flag</code> "
            "(20 % by default), and "
            "observers whose estimate zig-zags on at least half of the samples, at an amplitude above "
            "<code>metrics.chatter_threshold</code>, in a DOF that nothing disturbs: their tracking metrics do "
            "not show it. Metrics <code>saturation_fraction</code>, <code>wrench_shortfall</code>, "
            "<code>estimate_zigzag</code> and <code>estimate_chatter</code> give the numbers of every run.</p>"
            "<table><tr><th>run</th><th>controller</th><th>thrusters saturated</th>"
            "<th>chattering estimate (DOF: amplitude)</th></tr>", *rows, "</table>"]


def _faults_section(records: list[dict[str, Any]]) -> list[str]:
    """Per fault study: per fault case and controller the headline metrics (from the records; a failed run
    shows its time of failure), the lowest of each metric and case in bold."""
    ix = Index(records)
    parts: list[str] = []
    for study, what in FAULT_STUDIES:
        cases, ctrls, where = fault_cases(records, study)
        if not cases:
            continue

        lower = dict.fromkeys(ctrls, 0)
        n_cmp = 0
        rows = []
        for case in cases:
            cells = []
            for m, c, _ in FAULT_HEADLINE:
                vals = [fault_value(ix, where, case, k, m, c) for k in ctrls]
                have = [v for v in vals if v is not None]
                best = min(have) if len(have) > 1 else None
                for k, v in zip(ctrls, vals, strict=True):
                    sc = where.get((case, k))
                    failed = ix.get(sc, "failed_at", "t") if sc else None
                    if failed is not None:
                        cells.append(f"<td class=fails>failed at {fmt(failed)} s</td>")
                    else:
                        b = best is not None and v == best
                        cells.append(f"<td class=num>{'<b>' if b else ''}{fmt(v)}{'</b>' if b else ''}</td>")
            en = {k: fault_value(ix, where, case, k, "error_norm", "all") for k in ctrls}
            if case != "nominal" and all(v is not None for v in en.values()) and len(en) > 1:
                n_cmp += 1
                lower[min(en, key=lambda k: en[k])] += 1
            rows.append(f"<tr><td>{esc(case)}</td>" + "".join(cells) + "</tr>")
        parts.append(f'<h3 id="faults-{esc(study)}">{esc(study)}</h3><p>{esc(what)}. Lowest value of each metric and '
                     "case in bold. Lower error norm under a fault: " + ", ".join(
                         f"{esc(k)} in {lower[k]} of {n_cmp} cases" for k in ctrls) + ".</p>")
        parts.append("<table><tr><th rowspan=2>fault case</th>" + "".join(
            f"<th colspan={len(ctrls)}>{esc(h)}</th>" for _, _, h in FAULT_HEADLINE) + "</tr><tr>"
            + "".join(f"<th>{esc(k)}</th>" for _ in FAULT_HEADLINE for k in ctrls) + "</tr>" + "".join(rows)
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
            parts.append(f"<tr><td>{esc(r['what']) if j == 0 else ''}</td><td>{esc(lab)}</td>"
                         f"<td class=num>{fmt(r['default'][lab])}</td><td class=num>"
                         + " / ".join(fmt(v) for v in r["tuned"][lab]) + "</td>"
                         + (f"<td rowspan=2><b>{esc(r['verdict'])}</b></td>" if j == 0 else "") + "</tr>")
    parts.append("</table>")
    return parts


#: a swept value or metric at least this large is not put on a numeric axis (its ticks would overflow)
HUGE_AXIS = 1e100


def _tick(v: Any) -> str:
    """A swept number as a tick label (an integer beyond floats: its first digits and its length)."""
    try:
        return f"{v:.3g}"
    except (OverflowError, ValueError):
        text = str(v)
        return f"{text[:4]}…({len(text)} digits)"


def _sweep_figure(out: Path, study: str, keys: list[str], mc: tuple[str, str], rows: list[dict[str, Any]],
                  log_axes: list[str], axis: dict[str, str], label: str) -> Path | None:
    """A metric (``label``: its name and unit) against one swept value (a line per variant), or a heat map per
    variant for two; ``axis`` gives each swept key's axis label with its unit."""
    from marinesmc.analysis.plotting import color, pyplot, save

    if len(keys) not in (1, 2) or not any(r["value"] is not None for r in rows):
        return None
    plt = pyplot()
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    if len(keys) == 1:
        k = keys[0]
        fig, ax = plt.subplots(figsize=(7, 4.5))
        num = [r for r in rows if r["value"] is not None and isinstance(r["point"][k], int | float)
               and not isinstance(r["point"][k], bool)]
        # values beyond what an axis can span (a sweep over +-1e308): the points in order, labelled by value
        huge = any(abs(r["point"][k]) >= HUGE_AXIS or abs(r["value"]) >= HUGE_AXIS for r in num)
        order = sorted({r["point"][k] for r in num})
        for var in variants:
            pts = sorted((r["point"][k], r["value"]) for r in num if r["variant"] == var)
            if huge:
                pts = [(order.index(x), y) for x, y in pts if abs(y) < HUGE_AXIS]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=color(str(var)), label=str(var))
        if huge:
            ax.set_xticks(range(len(order)), [_tick(v) for v in order], rotation=45)
        elif k in log_axes:
            ax.set_xscale("log")
        ax.set_xlabel(axis[k])
        ax.set_ylabel(label)
        ax.legend(loc="best")
    else:
        kx, ky = keys

        def tag(v: Any) -> str:  # a hashable, readable label of any swept value (lists included)
            return _tick(v) if isinstance(v, float) else json.dumps(v) if isinstance(v, list | dict) else str(v)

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
            ax.set_xlabel(axis[kx])
            ax.set_ylabel(axis[ky])
            ax.set_title(str(var))
            fig.colorbar(im, ax=ax, label=label)
    fig.suptitle(f"{study}: {mc[0]}.{mc[1]} over the sweep (mean over each point's runs)")
    return save(fig, out / "figures" / f"sweep_{_safe(study)}.png")


def _axis_labels(out: Path, runs: list[dict[str, Any]], study: str, keys: list[str]) -> dict[str, str]:
    """Each swept key with its unit (:func:`marinesmc.scenario.units.field_unit`, read from the resolved scenario
    of the study's first run), e.g. ``controller.kp.x [N/m]``; "unit not declared" where the field gives none."""
    from marinesmc.scenario.units import field_unit

    first = next((r for r in runs if r.get("study") == study and r.get("sweep")), None)
    data: Any = None
    if first is not None:
        try:
            data = json.loads((out / f"{_safe(first.get('fleet') or first['scenario'])}.scenario.json").read_text(
                encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError):
            data = None
    out_: dict[str, str] = {}
    for k in keys:
        unit = None
        if isinstance(data, dict):
            try:
                unit = field_unit(data, k)
            except Exception:  # noqa: BLE001 - a damaged scenario file: no unit, said so
                unit = None
        out_[k] = f"{k} [{unit if unit else 'unit not declared'}]"
    return out_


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
        munit = next((str(r.get("unit") or "1") for r in records if mc and (r["metric"], r["channel"]) == mc), "1")
        label = f"{mc[0]}.{mc[1]} [{munit}]" if mc else (f"sweep_metric {asked}: no such record in these runs"
                                                         if asked else "no metric")
        axis = _axis_labels(out, runs, st, keys)
        parts.append(f'<h3 id="sweep-{esc(st)}">{esc(st)}</h3><table><tr><th>variant</th>'
                     + "".join(f"<th>{esc(axis[k])}</th>" for k in keys)
                     + f"<th>{esc(label)}</th><th>runs</th><th>failed</th></tr>")
        for r in rows:
            parts.append(f"<tr><td>{esc(r['variant'])}</td>" + "".join(
                f"<td class=num>{esc(fmt(r['point'][k]) if isinstance(r['point'][k], int | float) else r['point'][k])}"
                "</td>" for k in keys)
                + f"<td class=num>{fmt(r['value'])}</td><td class=num>{r['n']}</td>"
                f"<td class=num>{r['failed']}</td></tr>")
        parts.append("</table>")
        log_axes = next(r["sweep"].get("log_axes", []) for r in runs if r.get("study") == st and r.get("sweep"))
        fig = _sweep_figure(out, st, keys, mc, rows, log_axes, axis, label) if mc else None
        if fig is not None:
            parts.append(f'<figure><img src="figures/{esc(fig.name)}" alt="{esc(fig.stem)}" loading="eager">'
                         f"<figcaption>{esc(fig.stem)}</figcaption></figure>")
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
             "i of every variant uses draw i); statistics over runs with a value (missing: failed or undefined); "
             "the confidence interval of the mean is Student's t at 95 %. "
             "The draws and seeds are in each run's <code>options.monte_carlo</code>.</p>"]
    order = {m: i for i, m in enumerate(_MC_HEADLINE)}
    for st, gs in studies.items():
        gs.sort(key=lambda g: (order[g["metric"]], g["channel"], g["group"]))
        n = max(g["n"] for g in gs)
        parts.append(f"<h3>{esc(st)} ({n} runs per variant)</h3><table><tr><th>variant</th><th>metric</th>"
                     "<th>channel</th><th>unit</th><th>missing</th><th>mean</th><th>95 % CI of the mean</th>"
                     "<th>std</th><th>p05</th><th>median</th><th>p95</th></tr>")
        for g in gs:
            parts.append(f"<tr><td>{esc(g['group'].rsplit('.', 1)[-1])}</td><td>{esc(g['metric'])}</td>"
                         f"<td>{esc(g['channel'])}</td><td>{esc(g['unit'])}</td><td class=num>{g['n_missing']}</td>"
                         f"<td class=num>{fmt(g.get('mean'))}</td><td class=num>"
                         + (f"{fmt(g['ci95_low'])} … {fmt(g['ci95_high'])}" if "ci95_low" in g else "—") + "</td>"
                         + "".join(f"<td class=num>{fmt(g.get(k))}</td>" for k in ("std", "p05", "p50", "p95"))
                         + "</tr>")
        parts.append("</table>")
        variants = sorted({g["group"] for g in gs})
        pairs = [(a, b) for i, a in enumerate(variants) for b in variants[i + 1:]]
        if pairs:
            by = {(g["group"], g["metric"], g["channel"]): dict((k, v) for k, v in g["values"]) for g in gs}
            keys = sorted({(g["metric"], g["channel"]) for g in gs}, key=lambda mc: (order[mc[0]], mc[1]))
            parts.append("<table><tr><th>metric</th><th>channel</th>" + "".join(
                f"<th>{esc(a.rsplit('.', 1)[-1])} &lt; {esc(b.rsplit('.', 1)[-1])}</th>" for a, b in pairs) + "</tr>")
            for m, c in keys:
                cells = []
                for a, b in pairs:
                    va, vb = by.get((a, m, c), {}), by.get((b, m, c), {})
                    both = [k for k in va if k in vb and va[k] is not None and vb[k] is not None]
                    ties = sum(va[k] == vb[k] for k in both)
                    cells.append(f"<td class=num>{sum(va[k] < vb[k] for k in both)} of {len(both)}"
                                 + (f" ({ties} ties)" if ties else "") + "</td>")
                parts.append(f"<tr><td>{esc(m)}</td><td>{esc(c)}</td>" + "".join(cells) + "</tr>")
            parts.append("</table>")
    return parts


#: an assumptions cell lists at most this many runs in full; more are counted, the list folded away
WHO_LISTED = 8


def _names_cell(names: list[str]) -> str:
    if len(names) <= WHO_LISTED:
        return esc(", ".join(names))
    return f"<details><summary>{len(names)} runs</summary>{esc(', '.join(names))}</details>"


def _who(scs: list[str], others: list[str], n_runs: int) -> str:
    """Which runs an assumption's choice holds for: "all runs", "all but …" (the fewer), or the runs (a count
    with the list folded away where they are many)."""
    if not others and len(scs) >= n_runs:
        return "all runs"
    if not others:
        return f"all {len(scs)} runs that set it"
    if len(others) < len(scs):
        return "all but " + _names_cell(others)
    return _names_cell(scs)


def _img(name: str, caption: str) -> str:
    return (f'<figure><img src="figures/{esc(name)}" alt="{esc(caption)}" loading="lazy">'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


def _study_sections(out: Path, records: list[dict[str, Any]], runs: list[dict[str, Any]],
                    figs: list[Path]) -> list[str]:
    """A section per study that no paper owns and no other section shows (a user's study), and one for the
    scenarios outside any study: the comparison table of its variants (headline metrics with units, the mean
    over each variant's runs, the lowest of a study in bold) and each variant's time series (the figure of its
    first run, drawn here from its Parquet file if the study engine has not drawn it)."""
    groups = study_groups(runs)
    if not groups:
        return []
    have = {f.name for f in figs}
    parts = ['<h2 id="studies">Studies</h2><p class=small>Studies that no paper owns, and the scenarios run on '
             "their own: each variant's headline metrics (the mean over its runs: sweep points and Monte Carlo "
             "draws) and the time series of its first run (its first sweep point and draw; fault events shaded). "
             "Sweeps and Monte Carlo statistics have sections of their own below.</p>"]
    for group, variants in sorted(groups.items(), key=lambda kv: kv[0] == SCENARIOS_GROUP):
        cols, rows = study_rows(records, variants)
        title = "Scenarios outside any study" if group == SCENARIOS_GROUP else group
        parts.append(f'<h3 id="study-{esc(group)}">{esc(title)}</h3>')
        if cols:
            best = []
            for j in range(len(cols)):
                vals = [r["values"][j] for r in rows if r["values"][j] is not None]
                # scenarios outside a study are different problems: listed, not ranked
                best.append(min(vals) if len(vals) > 1 and group != SCENARIOS_GROUP else None)
            parts.append('<table class="study"><tr><th>variant</th><th>runs</th><th>failed</th>'
                         + "".join(f"<th>{esc(h)}</th>" for _, _, h in cols) + "</tr>")
            for r in rows:
                cells = []
                for j, v in enumerate(r["values"]):
                    b = best[j] is not None and v == best[j]
                    cells.append(f"<td class=num>{'<b>' if b else ''}{fmt(v)}{'</b>' if b else ''}</td>")
                parts.append(f"<tr><td>{esc(r['variant'])}</td><td class=num>{r['runs']}</td>"
                             f"<td class=num>{r['failed']}</td>" + "".join(cells) + "</tr>")
            parts.append("</table>")
        for v, run in representative(variants).items():
            name = run_figure_name(run["scenario"])
            if name not in have and (out / run["file"]).is_file():
                try:
                    run_figure(out / run["file"], out / "figures")
                except Exception as exc:  # noqa: BLE001 - a damaged file: named, the rest of the page is drawn
                    parts.append(f"<p class=fails>{esc(v)}: no figure ({esc(type(exc).__name__)} reading "
                                 f"{esc(run['file'])})</p>")
                    continue
                have.add(name)
            if name in have:
                parts.append(_img(name, f"{v}: {run['scenario']}"))
        if not representative(variants):
            parts.append("<p class=notrun>no time series (the runs failed, or ran with --no-series)</p>")
    return parts


def render(out: Path) -> Path:
    """Write ``out/index.html`` from the saved results in ``out``; return its path."""
    out = Path(out)
    mpath = out / "metrics.json"
    if not mpath.exists():
        raise ScenarioError("DIR", f"{out} has no metrics.json (run 'marinesmc reproduce --out {out}' first)")
    doc, records, runs, damaged = load_results(out)
    cl = claims(records)
    found = findings(records, runs)
    write_claims(out, cl, records, runs, found)
    figs = sorted((out / "figures").glob("*.png")) if (out / "figures").is_dir() else []
    parts: list[str] = []
    n_hold = sum(c.holds is True for c in cl)
    n_fail = sum(c.holds is False for c in cl)
    n_nr = sum(c.holds is None for c in cl)
    ran_papers = [p for p in PAPERS if any(r.get("paper") == p for r in runs)]
    shown = [c for c in cl if c.paper in ran_papers and c.verdict != "not run"]
    n_hold = sum(c.holds is True for c in shown)
    n_fail = sum(c.holds is False for c in shown)
    n_und = sum(c.holds is None for c in shown)
    n_nr = len(cl) - len(shown)
    study_parts = _study_sections(out, records, runs, figs)
    heading = "marinesmc reproduction report" if ran_papers else "marinesmc report"
    parts.append(f"<header><h1>{heading}</h1><p>marinesmc {esc(doc.get('package_version'))} · "
                 f"created {esc(doc.get('created', ''))} · {len(runs)} runs · wall time "
                 f"{fmt(doc.get('wall_time_s'))} s · machine {esc(doc.get('machine', 'unknown'))} · python "
                 f"{esc(doc.get('python_version', ''))} · numba {esc(doc.get('numba_version', ''))}</p></header><main>")
    mc_link = '<a href="#montecarlo">Monte Carlo</a>' if any(monte_carlo_group(r["scenario"]) for r in runs) \
        else ""
    fault_parts = _faults_section(records)
    fault_link = '<a href="#faults">Faults</a>' if fault_parts else ""
    flag_parts = _flags_section(actuator_flags(records))
    fault_link += '<a href="#flags">Saturation</a>' if flag_parts else ""
    study_link = '<a href="#studies">Studies</a>' if study_parts else ""
    parts.append("<nav>" + "".join(f'<a href="#{p}">{esc(PAPERS[p].TITLE)}</a>' for p in ran_papers) + study_link
                 + mc_link + fault_link + '<a href="#runs">Runs</a></nav>')
    if damaged:
        parts.append('<h2 id="damaged">Damaged or missing inputs</h2><p>These inputs of the report could not be '
                     "used; what depends on them is marked undecided or not run, never decided from them.</p><ul>"
                     + "".join(f"<li>{esc(d)}</li>" for d in damaged) + "</ul>")
    if shown:
        parts.append(f'<h2 id="summary">Summary: the claims of the papers that ran</h2><p>{n_hold} hold, {n_fail} '
                     f"do not hold{f', {n_und} undecided' if n_und else ''}"
                     + (f"; {n_nr} other claims not run (their studies were not run: 'marinesmc reproduce' with no "
                        "ids runs them all). " if n_nr else ". ")
                     + "Each claim is decided from our metrics with the spec's defaults (a row that starts with … "
                     "repeats the claim above it under the alternative reading it names); the numbers are in the "
                     "last column. The papers' own tables and figures were made with details the papers do not give "
                     "(see each section's assumptions).</p>")
        parts.append('<table id="claims"><tr><th>paper</th><th>claim</th><th>ours</th><th>robust?</th>'
                     "<th>numbers that decide it</th></tr>")
        for c in shown:
            parts.append(f"<tr><td>{esc(PAPERS[c.paper].TITLE)}</td><td>{esc(c.text)}</td>"
                         f"<td>{_status(c.holds, c.verdict)}</td><td>{_robust_cell(c)}</td>"
                         f"<td>{esc(c.evidence)}</td></tr>")
        parts.append("</table>")
    elif not ran_papers:
        parts.append(f'<p class="small" id="no-papers">No paper\'s study ran here: the papers\' {len(cl)} claims are '
                     "not shown ('marinesmc reproduce' with no ids runs them).</p>")
    parts.extend(_findings_table(found))
    parts.extend(flag_parts)
    cmp_summary, cmp_section = _comparison_parts(records, figs)
    if cmp_summary:
        parts.append('<table id="beyond-summary"><tr><th>study</th><th>what it compares</th><th>measured</th></tr>'
                     + "".join(cmp_summary) + "</table>")
    paper_of = {r["scenario"]: r.get("paper") for r in runs}
    group_of = {r["scenario"]: r.get("study") or r["scenario"] for r in runs}  # a run's study (or itself)
    group_size: dict[str, int] = {}
    for g in group_of.values():
        group_size[g] = group_size.get(g, 0) + 1
    for paper in ran_papers:
        mod = PAPERS[paper]
        title, sub, doc_page = mod.TITLE, mod.SUBTITLE, mod.PAGE
        parts.append(f'<section id="{paper}" class="paper"><h2>{esc(title)} — {esc(sub)}</h2>')
        pr = [r for r in runs if r.get("paper") == paper]
        parts.append(f'<p class="small">{len(pr)} runs; equations, parameters and ambiguities on the reproduction '
                     f"page <code>{esc(doc_page)}</code>.</p>")
        note = _paper_note(paper, records)
        if note:
            parts.append(f'<p class="note">{esc(note)}</p>')
        parts.append("<h3>Claims</h3><table><tr><th>claim</th><th>ours</th><th>robust?</th><th>numbers</th></tr>")
        for c in (c for c in cl if c.paper == paper):
            parts.append(f"<tr><td>{esc(c.text)}</td><td>{_status(c.holds, c.verdict)}</td><td>{_robust_cell(c)}</td>"
                         f"<td>{esc(c.evidence)}</td></tr>")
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
                    out_.append(f"<tr><td>{esc(r['scenario'])}</td><td>{esc(r['metric'])}</td>"
                                f"<td>{esc(r['channel'])}</td><td>{esc(r['unit'])}</td>"
                                f"<td class=num>{fmt(r['value'])}</td><td class=num>{fmt(r['paper_value'])}</td>"
                                f"<td class=num>{fmt(ratio)}</td></tr>")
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
                parts.append(f'<figure><img src="figures/{esc(f.name)}" alt="{esc(f.stem)}" loading="eager">'
                             f"<figcaption>{esc(f.stem)}</figcaption></figure>")
        else:
            parts.append("<p class=notrun>no figures (the paper's scenarios were not run, or ran without "
                         "time series: --no-series)</p>")
        amb = _ambiguities(out, runs, paper)
        parts.append(f"<h3>Assumptions and options</h3><p class=small>A-n: the ambiguity of that number on the "
                     f"reproduction page <code>{esc(doc_page)}</code> (section 'Ambiguities and our choices'); where "
                     "runs differ, each choice lists its scenarios.</p>")
        if amb:
            n_runs = len({r.get("fleet") or r["scenario"] for r in pr})
            parts.append("<table><tr><th>item</th><th>choice</th><th>runs</th></tr>")
            for k in sorted(amb, key=_akey):
                for choice, scs in amb[k].items():
                    others = [x for c2, xs in amb[k].items() if c2 != choice for x in xs]
                    parts.append(f"<tr><td>{esc(k)}</td><td>{esc(choice)}</td><td>{_who(scs, others, n_runs)}"
                                 "</td></tr>")
            parts.append("</table>")
        parts.append("</section>")
    parts.extend(study_parts)
    parts.extend(cmp_section)
    tuned = _tuned_section(records)
    parts.extend(tuned)
    if tuned:  # the papers' comparisons ran: the benchmark's verdict beside them
        parts.extend(_benchmark_parts(records))
    parts.extend(_sweep_sections(out, records, runs))
    parts.extend(fault_parts)
    parts.extend(_monte_carlo_section(records))
    py = [r for r in runs if r.get("python_controller")]
    if py:  # what a controller written in Python costs, in its runs
        parts.append('<h2 id="python">Python controllers</h2><p class=small>Wall time per control step of the '
                     "controller's own code and of the loop around it (the Plant), in these runs.</p><table><tr>"
                     "<th>run</th><th>class</th><th>control steps</th><th>its code (ms per step)</th>"
                     "<th>the loop (us per step)</th></tr>" + "".join(
                         f"<tr><td>{esc(r['scenario'])}</td><td><code>{esc(Path(r['python_controller']['object']).name)}"
                         f"</code></td><td class=num>{r['python_controller']['steps']}</td>"
                         f"<td class=num>{fmt(1e3 * r['python_controller']['step_s'])}</td>"
                         f"<td class=num>{fmt(1e6 * r['python_controller']['loop_s'])}</td></tr>" for r in py)
                     + "</table>")
    parts.append('<h2 id="runs">Runs</h2><details><summary>wall time per scenario</summary><table><tr><th>scenario'
                 "</th><th>paper</th><th>wall time (s)</th><th>file</th><th>status</th></tr>")
    for r in runs:
        st = (("expected failure: " if r.get("expected_failure") else "UNEXPECTED failure: ") + str(r["failed"])) \
            if r.get("failed") else r.get("_file_state") or "ok"
        parts.append(f"<tr><td>{esc(r['scenario'])}</td><td>{esc(r.get('paper') or '')}</td>"
                     f"<td class=num>{fmt(r.get('wall_time_s'))}</td><td>{esc(r.get('file') or '')}</td>"
                     f"<td>{esc(st)}</td></tr>")
    parts.append("</table></details></main>")
    page = (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>{heading}</title>"
            f"<style>{CSS}</style><script>{_CHECK_JS}</script></head><body>" + "".join(parts) + "</body></html>")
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
    from marinesmc._io import MAX_FILE_BYTES, read_limited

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
        if r.get("sweep") is not None:
            why = _sweep_problem(r["sweep"])
            if why is not None:  # its sweep section would be drawn from garbage: left out, and named
                damaged.append(f"run {r['scenario']}: its sweep entry {why} (the run is not in the sweep section)")
                r["sweep"] = None
        runs.append(r)
    return doc, records, runs, damaged


def _sweep_problem(sw: Any) -> str | None:
    """Why a run's ``sweep`` entry of metrics.json cannot be used, or None: a table with ``axes`` (axis ->
    list of values), ``point`` (the same axes -> values), an integer ``index``, a ``variant`` name and
    ``log_axes`` (a list of axes), as the study engine writes it."""
    if not isinstance(sw, dict):
        return "is not a table"
    axes, point = sw.get("axes"), sw.get("point")
    if not isinstance(axes, dict) or not axes or not all(isinstance(k, str) and isinstance(v, list) and v
                                                          for k, v in axes.items()):
        return "has no axes (axis -> list of values)"
    if not isinstance(point, dict) or set(point) != set(axes):
        return "has a point that is not one value per axis"
    if not isinstance(sw.get("index"), int) or isinstance(sw.get("index"), bool):
        return "has no integer index"
    if not isinstance(sw.get("variant"), str | None):
        return "has a variant that is not a name"
    log_axes = sw.get("log_axes", [])
    if not isinstance(log_axes, list) or not all(isinstance(a, str) for a in log_axes):
        return "has log_axes that are not a list of axes"
    metric = sw.get("metric")
    if metric is not None and not isinstance(metric, str):
        return "has a metric that is not a name"
    return None


def write_claims(out: Path, cl: list[Claim], records: list[dict[str, Any]],
                 runs: list[dict[str, Any]], found: list[Finding] | None = None) -> Path:
    """``out/claims.json``: every claim (paper, text, verdict, evidence and the numbers that decide it) and
    the comparisons beyond the papers; ``found``: the findings of ``records`` and ``runs`` where the caller
    has them (:func:`~marinesmc.studies.comparisons.findings`), else computed here."""
    from marinesmc._io import write_text_atomic
    from marinesmc._version import __version__

    doc = {"package_version": __version__, "claims": claims_json(records, cl),
           "findings": [{**{k: getattr(f, k) for k in Finding.__dataclass_fields__}, "ratio": f.ratio}
                        for f in (findings(records, runs) if found is None else found)],
           "comparisons": [{"study": st, "what": what,
                            "rows": [{"controller": lab, **{f"{m}.{c}": v for (m, c, _), v in
                                                            zip(head, vals, strict=True)}}
                                     for lab, vals in rows]}
                           for st, what, head, rows in ((st, what, head, comparison_rows(records, st, head))
                                                        for st, what, head in COMPARISONS) if rows],
           "tuned_comparisons": tuned_verdicts(records),
           "flags": actuator_flags(records)}
    return write_text_atomic(out / "claims.json", json.dumps(doc, indent=1, allow_nan=False))


# ---- the benchmark's leaderboard
def _ci(s: dict[str, Any] | None) -> str:
    if not s or s.get("mean") is None:
        return "–"
    if s.get("ci95_low") is None:
        return fmt(s["mean"])
    return f"{fmt(s['mean'])} [{fmt(s['ci95_low'])}, {fmt(s['ci95_high'])}]"


def benchmark_section(doc: dict[str, Any], heading: str = "Benchmark") -> str:
    """The leaderboard as an HTML section: per task, each controller's rank (ties said), normalised error,
    effort and chattering with their 95 % confidence intervals, failure rate and the spread of the search's best
    objective over its seeds; then the summary rank over the tasks."""
    b = doc["budget"]
    parts = [f'<h2 id="benchmark">{esc(heading)}</h2>',
             f"<p>Each controller tuned on each task under the same budget ({b['trials']} trials per search, "
             f"{b['seeds']} searches, {b['tuning_draws']} tuning draws each), then evaluated on {b['draws']} "
             "held-out draws. The normalised error is the task's objective divided by its scale; a rank is shared "
             f"where a paired Wilcoxon test over the shared draws does not separate two controllers (p &ge; "
             f"{ALPHA_TEXT}).</p>"]
    if doc.get("summary"):
        parts.append("<h3>Summary over the tasks</h3><table><tr><th>controller</th><th>mean rank</th>"
                     "<th>tasks</th></tr>" + "".join(
                         f"<tr><td>{esc(r['name'])}</td><td class=num>{fmt(r['mean_rank'])}</td>"
                         f"<td class=num>{r['tasks']}</td></tr>" for r in doc["summary"]) + "</table>")
    for name, t in doc["tasks"].items():
        parts.append(f"<h3>{esc(name)}</h3><p>{esc(t['description'])}. Objective <code>{esc(t['objective'])}"
                     f"</code> / {fmt(t['scale'])}.</p><table><tr><th>rank</th><th>controller</th>"
                     "<th>normalised error [95 % CI]</th><th>effort</th><th>chattering</th><th>failure rate</th>"
                     "<th>search spread over seeds</th></tr>")
        rows = t["controllers"]
        order = [r["name"] for r in t["ranking"]] + [n for n, r in rows.items() if not r.get("applicable")]
        for n in order:
            r = rows[n]
            if not r.get("applicable"):
                parts.append(f"<tr><td>–</td><td>{esc(n)}</td><td colspan=5 class=small>not applicable: "
                             f"{esc(r.get('why', ''))}</td></tr>")
                continue
            rk = f"{r['rank']}{' (tie)' if r.get('tie') else ''}"
            who = esc(n) + (" <span class=small>(shipped)</span>" if r.get("shipped") else "")
            parts.append(f"<tr><td>{esc(rk)}</td><td>{who}</td><td class=num>{_ci(r['error'])}</td>"
                         f"<td class=num>{_ci(r['effort'])}</td><td class=num>{_ci(r['chattering'])}</td>"
                         f"<td class=num>{fmt(r['failure_rate'])}</td>"
                         f"<td class=num>{fmt(r['search'].get('spread'))}</td></tr>")
        parts.append("</table>")
    return "".join(parts)


#: the benchmark's significance level as the page states it
ALPHA_TEXT = "0.05"


def benchmark_html(doc: dict[str, Any]) -> str:
    """The page ``benchmark.html``: the leaderboard (:func:`benchmark_section`) and the machine it ran on."""
    m = doc.get("machine", {})
    body = benchmark_section(doc, "Leaderboard") + (
        f"<p class=small>{esc(m.get('cpu', ''))}, Python {esc(m.get('python', ''))}, marinesmc "
        f"{esc(m.get('marinesmc', ''))}; {fmt(doc.get('wall_time_s'))} s.</p>")
    return (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>marinesmc benchmark</title>"
            f"<style>{CSS}</style><script>{_CHECK_JS}</script></head><body><main>{body}</main></body></html>")


#: the papers' comparisons the benchmark decides again: (task, paper and claim, proposed kind, other kind, the
#: tuned comparison's study of the same claim or None)
BENCHMARK_CLAIMS = (
    ("circle-delay", "Tugal et al. 2022, Exp. 1: SMC-TDE tracks the circle with the 200 ms delay better than PID",
     "smc_tde", "pid", "tuned-tugal2022-circle"),
    ("rov-station-waves", "Tugal et al. 2022: SMC-TDE rejects waves better than PID (here: station keeping)",
     "smc_tde", "pid", None),
)


def benchmark_verdicts(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """For each of :data:`BENCHMARK_CLAIMS` whose task both controllers ran: the ranks and what the benchmark
    finds (``holds``: the proposed controller ranks above the other, ``reversed``: below, ``tie``)."""
    out = []
    for task, claim, a, b, tuned in BENCHMARK_CLAIMS:
        t = doc.get("tasks", {}).get(task)
        if t is None:
            continue
        rows = t["controllers"]
        if not (rows.get(a, {}).get("rank") and rows.get(b, {}).get("rank")):
            continue
        ra, rb = rows[a]["rank"], rows[b]["rank"]
        out.append({"task": task, "claim": claim, "proposed": a, "other": b, "tuned_study": tuned, "ranks": (ra, rb),
                    "finds": "holds" if ra < rb else "reversed" if ra > rb else "tie",
                    "errors": (rows[a]["error"].get("mean"), rows[b]["error"].get("mean"))})
    return out


def _benchmark_parts(records: list[dict[str, Any]]) -> list[str]:
    """The shipped leaderboard of the built-in controllers, and what it says of the papers' comparisons beside
    the tuned comparisons' verdicts."""
    try:
        doc = json.loads(LEADERBOARD.read_text())
    except (OSError, ValueError):
        return []
    parts = [benchmark_section(doc, "Benchmark: the built-in controllers on the standard tasks"),
             "<p class=small>Regenerated by <code>marinesmc benchmark --builtin</code>; a controller of your own "
             "is ranked against it by <code>marinesmc benchmark my_controller.py</code>.</p>"]
    vs = benchmark_verdicts(doc)
    if vs:
        tuned = {r["study"]: r["verdict"] for r in tuned_verdicts(records)}
        parts.append("<h3>The papers' comparisons, the tuned comparisons and the benchmark</h3><table><tr>"
                     "<th>the paper says</th><th>tuned comparison</th><th>the benchmark finds</th></tr>")
        for v in vs:
            tv = tuned.get(v["tuned_study"], "–")
            parts.append(f"<tr><td>{esc(v['claim'])}</td><td>{esc(tv)}</td><td><b>{esc(v['finds'])}</b> "
                         f"(ranks {v['ranks'][0]} vs {v['ranks'][1]}; normalised error {fmt(v['errors'][0])} vs "
                         f"{fmt(v['errors'][1])})</td></tr>")
        parts.append("</table>")
    return parts
