"""The package's figure files from one render: the PNG that ``plotting.save`` writes is the one savefig's tight
bounding box gives (its size, its text chunks, its pixels up to anti-aliasing at a sub-pixel offset), also where
an artist sits beyond the figure's edge (then savefig draws it) or the figure has its own layout engine."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from marinesmc.analysis.plotting import axis_labels, pyplot, save

plt = pyplot()


def _figure(legend_outside: bool = False, layout: str | None = None):
    fig, axes = plt.subplots(2, 1, figsize=(6, 4), sharex=True, layout=layout)
    t = np.linspace(0.0, 10.0, 500)
    for i, ax in enumerate(axes):
        ax.plot(t, np.sin(t + i), label=f"sin {i}")
        ax.set_ylabel(f"y{i} [m]")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5) if legend_outside else None)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("a title")
    return fig


def _pixels(path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=float)


@pytest.mark.parametrize("legend_outside", [False, True])
def test_a_png_is_the_tight_box_of_one_render(tmp_path, legend_outside):
    ours = save(_figure(legend_outside), tmp_path / "ours.png")
    fig = _figure(legend_outside)
    fig.savefig(tmp_path / "theirs.png", bbox_inches="tight")
    plt.close(fig)
    a, b = _pixels(ours), _pixels(tmp_path / "theirs.png")
    assert a.shape == b.shape
    assert np.mean(np.abs(a - b)) < 8.0  # the same drawing; edges differ by anti-aliasing only
    assert [ax["y"] for ax in axis_labels(ours)] == ["y0 [m]", "y1 [m]"]
    with Image.open(ours) as im:
        assert im.info["Software"].startswith("Matplotlib") and round(im.info["dpi"][0]) == 100


def test_an_artist_beyond_the_edge_is_in_the_file(tmp_path):
    fig = _figure()
    fig.text(1.05, 0.5, "beyond the right edge")
    ours = save(fig, tmp_path / "ours.png")
    fig = _figure()
    fig.text(1.05, 0.5, "beyond the right edge")
    fig.savefig(tmp_path / "theirs.png", bbox_inches="tight")
    plt.close(fig)
    assert _pixels(ours).shape == _pixels(tmp_path / "theirs.png").shape
    with Image.open(ours) as im:
        assert im.size[0] > 600  # wider than the figure: the text is drawn


def test_a_constrained_figure_is_written_whole(tmp_path):
    fig = _figure(True, "constrained")
    ours = save(fig, tmp_path / "ours.png")
    with Image.open(ours) as im:
        assert im.size == (600, 400)
    assert fig.number not in plt.get_fignums()  # closed


def test_other_formats_go_through_savefig(tmp_path):
    out = save(_figure(), tmp_path / "fig.svg")
    assert out.read_text(encoding="utf-8").lstrip().startswith("<?xml")
