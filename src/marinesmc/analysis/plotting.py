"""Figure helpers: one colour per controller everywhere, labelled axes with units, PNG output.

Angles are plotted in degrees where the axis says so (deg); everything inside stays in radians.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: one colour per controller label, used by every figure and the report
CONTROLLER_COLORS = {
    "reference": "#222222",
    "FSMC-FDO": "#1f77b4",
    "FSMC": "#17becf",
    "CSMC": "#d62728",
    "PID": "#2ca02c",
    "MACSMC-NDOB": "#1f77b4",
    "CSMC-NDOB": "#ff7f0e",
    "AFONFTSMC": "#1f77b4",
    "NTSMC": "#d62728",
    "AFONFTSMC w/o NLDO": "#ff7f0e",
    "Backstepping": "#9467bd",
    "USV1": "#1f77b4",
    "USV2": "#e377c2",
    "SMC-TDE": "#1f77b4",
    "true": "#222222",
    "estimate": "#1f77b4",
}
_FALLBACK = ["#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"]


def color(label: str) -> str:
    """The colour (hex string) of a controller label: its CONTROLLER_COLORS entry, else a fallback colour
    chosen from the label's characters (the same label always gets the same colour)."""
    if label in CONTROLLER_COLORS:
        return CONTROLLER_COLORS[label]
    return _FALLBACK[sum(map(ord, label)) % len(_FALLBACK)]


def pyplot():
    """matplotlib.pyplot for the package's figure files. Where nothing has imported pyplot yet (the command line,
    a worker process) it is put on the non-interactive Agg backend with the package's figure style (dpi, grid,
    font sizes); in a session that already uses pyplot (a notebook, a script with its own figures) its backend
    and style are left as the user has them."""
    import sys

    import matplotlib

    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        return plt
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # titles at the top of their axes (no figure puts ticks there): matplotlib then skips measuring every tick
    # label to place them (a third of a figure's drawing)
    plt.rcParams.update({"figure.dpi": 100, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9,
                         "legend.fontsize": 8, "axes.titlesize": 10, "axes.titley": 1.0})
    return plt


#: the most samples a figure plots of one time series (see :func:`decimate`)
PLOT_SAMPLES = 4000


def plot_step(n_samples: int, n_max: int = PLOT_SAMPLES) -> int:
    """Every how many samples a figure plots of a series of ``n_samples`` (see :func:`decimate`)."""
    return max(1, n_samples // n_max)


def decimate(t: np.ndarray, n_max: int = PLOT_SAMPLES) -> slice:
    """A slice that keeps at most about n_max samples of a time series (for plotting only)."""
    return slice(None, None, plot_step(len(t), n_max))


def plot_paths(ax, runs: dict, i_h: int, i_v: int, xlabel: str, ylabel: str) -> None:
    """Paths in a plane: the (first run's) reference dashed, then each run in its controller's colour;
    DOF i_h on the horizontal axis, i_v on the vertical, equal scales."""
    ref = next(iter(runs.values()))
    ax.plot(ref.eta_ref[:, i_h], ref.eta_ref[:, i_v], color=color("reference"), ls="--", label="reference")
    for lab, r in runs.items():
        ax.plot(r.eta[:, i_h], r.eta[:, i_v], color=color(lab), lw=1.0, label=lab)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")


#: the PNG text chunk that lists a figure's axes and their labels (see :func:`axis_labels`)
AXES_KEY = "marinesmc:axes"


def axes_of(fig) -> list[dict[str, str]]:
    """Every axis of ``fig`` with its title and labels ({"title", "x", "y"}; a colour bar's label is its y)."""
    return [{"title": ax.get_title(loc="left") or ax.get_title(), "x": ax.get_xlabel(), "y": ax.get_ylabel()}
            for ax in fig.axes]


def axis_labels(path: str | Path) -> list[dict[str, str]]:
    """The axes and labels a PNG figure written by :func:`save` records (empty for other files)."""
    import json

    from PIL import Image

    with Image.open(path) as im:
        text = im.info.get(AXES_KEY)
    return json.loads(text) if text else []


def save(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix, tight bounding box; atomically, through a
    temporary file beside it), close the figure and return ``path``. A PNG records its axes and their
    labels in a text chunk (:func:`axis_labels`), so that a reader can check the units without the figure.

    A PNG is rendered once (:func:`_png_once`): the tight bounding box is cut out of that render, where
    matplotlib's ``bbox_inches="tight"`` renders a figure twice (a layout pass, then the drawing)."""
    import json

    from marinesmc._io import atomic_path

    path = Path(path)
    png = path.suffix.lower() == ".png"
    meta = {AXES_KEY: json.dumps(axes_of(fig))} if png else None
    with atomic_path(path) as tmp:
        if not (png and _png_once(fig, tmp, meta)):
            fig.savefig(tmp, bbox_inches="tight", format=path.suffix.lstrip(".").lower() or None, metadata=meta)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def _png_once(fig, path: Path, meta: dict[str, str]) -> bool:
    """Write ``fig`` as a PNG to ``path`` from one Agg render, as ``savefig(bbox_inches="tight")`` would: the
    figure's tight bounding box, padded by ``savefig.pad_inches`` (the padding in the figure's face colour). A
    figure laid out by its constrained layout engine, which already fits its artists inside the figure with
    the engine's own padding, is written whole. False (nothing written) where this render cannot give that
    file: savefig settings other than the defaults (dpi, face and edge colour, transparency), a face colour
    that is not opaque, a window's canvas at a device pixel ratio other than 1 (its figure's dpi is scaled), or
    an artist beyond the figure's edge (a tight box larger than the render)."""
    import matplotlib as mpl
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import to_rgba
    from matplotlib.image import imsave
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    rc = mpl.rcParams
    face = to_rgba(fig.get_facecolor())
    if (rc["savefig.dpi"] != "figure" or rc["savefig.transparent"] or rc["savefig.facecolor"] != "auto"
            or rc["savefig.edgecolor"] != "auto" or face[3] != 1.0 or fig.canvas.device_pixel_ratio != 1
            or not isinstance(rc["savefig.pad_inches"], int | float)):
        return False
    old = fig.canvas
    canvas = old if type(old) is FigureCanvasAgg else FigureCanvasAgg(fig)
    try:
        canvas.draw()
        renderer = canvas.get_renderer()
        buf = np.asarray(renderer.buffer_rgba())
        if isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine):
            imsave(path, buf, format="png", dpi=fig.dpi, metadata=meta)
            return True
        h_px, w_px = buf.shape[:2]
        dpi = fig.dpi
        box = fig.get_tightbbox(renderer)
        if box is None or box.x0 * dpi < 0 or box.y0 * dpi < 0 or box.x1 * dpi > w_px or box.y1 * dpi > h_px:
            return False
        padded = box.padded(rc["savefig.pad_inches"])
        # the pixel size that savefig gives the padded box (matplotlib's canvas size: truncated, 1e-8 px tolerance)
        w, h = int(padded.width * dpi + 1e-8), int(padded.height * dpi + 1e-8)
        left, top = round(padded.x0 * dpi), round(h_px - padded.y0 * dpi - h)  # its corner in the render's rows
        out = np.empty((h, w, 4), np.uint8)
        out[...] = np.round(np.asarray(face) * 255).astype(np.uint8)
        c0, r0, c1, r1 = max(left, 0), max(top, 0), min(left + w, w_px), min(top + h, h_px)
        out[r0 - top:r1 - top, c0 - left:c1 - left] = buf[r0:r1, c0:c1]
        imsave(path, out, format="png", dpi=dpi, metadata=meta)
        return True
    finally:
        if canvas is not old:
            fig.set_canvas(old)
