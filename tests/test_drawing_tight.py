"""visplan.drawing.scene.save_figure: one layout pass gives the picture matplotlib's own
``bbox_inches="tight"`` gives by drawing twice.

Oracle: matplotlib itself, ``fig.savefig(..., bbox_inches="tight")`` of the same figure, byte
for byte, on the lab's map with every label (the text is what the crop depends on) and on a
figure whose labels run out of the axes on every side.
"""

from __future__ import annotations

import io

import pytest

from visplan.drawing.scene import draw_scene, new_figure, save_figure, side_legend
from visplan.scene import load_scene


def _lab_figure():
    scene = load_scene("lab")
    fig, ax = new_figure(scene.environment.bounds)
    draw_scene(ax, scene, labels=True)
    ax.set_title("a title\nof two lines")
    side_legend(ax)
    return fig


def _overhanging_figure():
    fig, ax = new_figure((0.0, 0.0, 1.0, 1.0))
    ax.plot([0, 1], [0, 1])
    for x, y, ha in [(-0.4, 0.5, "right"), (1.4, 0.5, "left"), (0.5, 1.5, "center")]:
        ax.text(x, y, "far out of the axes", ha=ha, fontsize=12)
    ax.set_xlabel("x [m]")
    return fig


@pytest.mark.parametrize("make", [_lab_figure, _overhanging_figure])
def test_png_is_the_bytes_of_the_tight_savefig(tmp_path, make):
    fig = make()
    want = io.BytesIO()
    fig.savefig(want, format="png", dpi=110, bbox_inches="tight")
    save_figure(fig, tmp_path / "map.png")
    assert (tmp_path / "map.png").read_bytes() == want.getvalue()
    # And the figure is left as it was: a second tight save still agrees.
    again = io.BytesIO()
    fig.savefig(again, format="png", dpi=110, bbox_inches="tight")
    assert again.getvalue() == want.getvalue()


def test_vector_formats_are_still_cropped_by_matplotlib(tmp_path):
    fig = _overhanging_figure()
    save_figure(fig, tmp_path / "map.svg")
    want = io.StringIO()
    fig.savefig(want, format="svg", dpi=110, bbox_inches="tight")
    got = (tmp_path / "map.svg").read_text()
    head = [line for line in want.getvalue().splitlines() if line.startswith("<svg")]
    assert head and head[0] in got  # the same width, height and viewBox
