"""visplan.drawing.canvas.TextCanvas: the same pixels as a plain Agg canvas, text measured once.

Oracles: matplotlib's own Agg canvas and renderer. The lab's run map saved through
:func:`visplan.drawing.scene.save_figure` on a :class:`TextCanvas` is byte for byte the PNG
of the same figure on a plain ``FigureCanvasAgg`` saved with ``bbox_inches="tight"``, the
first time and once the table of sizes is full; and every size the shared table gives is the
one a fresh ``RendererAgg`` measures, for random strings, fonts and dpi, under changed
hinting, kerning and font-family settings, after the properties object is changed in place.
"""

from __future__ import annotations

import io

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.font_manager import FontProperties

from visplan.drawing import canvas
from visplan.drawing.canvas import TextCanvas, _Renderer
from visplan.drawing.run import run_figure
from visplan.scene import load_scene


def _run_map(path, plain: bool):
    """The run map of the lab with every label; ``plain``: on matplotlib's own canvas, saved
    with its own tight crop (the oracle)."""
    import visplan.drawing.run as run

    saved = {}

    def keep(fig, p, dpi=110):
        saved["fig"] = fig

    scene = load_scene("lab")
    kw = dict(
        tommy_track=[(3.0, 6.0), (4.0, 6.5), (5.5, 5.0)],
        lily_track=[(12.0, 6.0), (10.0, 5.0)],
        detection_pose=(5.5, 5.0, 0.3),
        lily_estimate=(10.1, 5.1),
        title="lab (seed 0): detected",
    )
    if not plain:
        run_figure(scene, None, path=str(path), **kw)
        return path.read_bytes()
    real = run.save_figure
    run.save_figure = keep
    try:
        run_figure(scene, None, path=str(path), **kw)
    finally:
        run.save_figure = real
    fig = saved["fig"]
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def test_run_map_is_the_bytes_of_a_plain_agg_canvas(tmp_path):
    canvas._SIZES.clear()
    want = _run_map(tmp_path / "want.png", plain=True)
    assert _run_map(tmp_path / "first.png", plain=False) == want  # table empty at first
    assert len(canvas._SIZES) > 20
    assert _run_map(tmp_path / "again.png", plain=False) == want  # every size from the table


def test_the_figures_canvas_is_a_text_canvas():
    from visplan.drawing.scene import new_figure

    fig, _ = new_figure((0.0, 0.0, 1.0, 1.0))
    assert isinstance(fig.canvas, TextCanvas)
    assert isinstance(fig.canvas.get_renderer(), _Renderer)


_FAMILIES = ["sans-serif", "serif", "monospace", "DejaVu Sans", "DejaVu Sans Mono"]
_TEXTS = [
    "",
    " ",
    "x [m]",
    "desk-north",
    "TOMMY when it saw LILY",
    "\u00e9t\u00e9 \u2026",
    "1e-06",
    "W" * 30,
]


def _random_prop(rng: np.random.Generator) -> FontProperties:
    return FontProperties(
        family=_FAMILIES[int(rng.integers(len(_FAMILIES)))],
        size=float(rng.choice([5.5, 7, 8, 9, 10, 12.5, 24])),
        weight=str(rng.choice(["normal", "bold"])),
        style=str(rng.choice(["normal", "italic"])),
    )


def _plain(s: str, prop: FontProperties, dpi: float):
    return RendererAgg(10, 10, dpi).get_text_width_height_descent(s, prop, False)


# Two of the settings tried (hinting and kerning factors) are deprecated in matplotlib 3.11;
# while they exist they change sizes, so the table must tell them apart.
@pytest.mark.filterwarnings("ignore::matplotlib.MatplotlibDeprecationWarning")
@pytest.mark.parametrize("seed", range(6))
def test_sizes_are_those_a_plain_renderer_measures(seed):
    rng = np.random.default_rng(seed)
    canvas._SIZES.clear()
    settings = [
        {},
        {"text.hinting": "none"},
        {"text.hinting_factor": 1},
        {"text.kerning_factor": 6},
        {"font.sans-serif": ["DejaVu Serif"]},
        {"font.family": ["monospace"]},
    ]
    for _ in range(60):
        s = _TEXTS[int(rng.integers(len(_TEXTS)))]
        prop = _random_prop(rng)
        dpi = float(rng.choice([72, 110, 200]))
        with matplotlib.rc_context(settings[int(rng.integers(len(settings)))]):
            # Each string is asked under one setting and then under others: a size kept
            # from other settings would be found here.
            got = _Renderer(10, 10, dpi).get_text_width_height_descent(s, prop, False)
            assert got == _plain(s, prop, dpi)


@pytest.mark.filterwarnings("ignore::matplotlib.MatplotlibDeprecationWarning")
def test_settings_that_change_a_size_are_told_apart():
    """The oracle case by hand: hinting changes this string's width, and so must the table's."""
    canvas._SIZES.clear()
    prop = FontProperties(size=7)
    s = "TOMMY when it saw LILY"
    a = _Renderer(10, 10, 110).get_text_width_height_descent(s, prop, False)
    with matplotlib.rc_context({"text.hinting": "none", "text.hinting_factor": 1}):
        b = _Renderer(10, 10, 110).get_text_width_height_descent(s, prop, False)
        assert b == _plain(s, prop, 110)
    assert a == _plain(s, prop, 110)
    assert a != b


def test_a_properties_object_changed_in_place_is_measured_anew():
    canvas._SIZES.clear()
    prop = FontProperties(size=7)
    r = _Renderer(10, 10, 110)
    small = r.get_text_width_height_descent("desk", prop, False)
    prop.set_size(20)
    big = r.get_text_width_height_descent("desk", prop, False)
    assert big == _plain("desk", prop, 110)
    assert big[0] > small[0]


def test_mathtext_is_measured_by_matplotlib():
    prop = FontProperties(size=9)
    got = _Renderer(10, 10, 110).get_text_width_height_descent(r"$x^2_i$", prop, True)
    want = RendererAgg(10, 10, 110).get_text_width_height_descent(r"$x^2_i$", prop, True)
    assert got == want


def test_one_string_at_two_dpi_and_as_plain_text_and_mathtext():
    canvas._SIZES.clear()
    prop = FontProperties(size=9)
    for dpi in (72, 200, 72):
        got = _Renderer(10, 10, dpi).get_text_width_height_descent("x [m]", prop, False)
        assert got == _plain("x [m]", prop, dpi)
    s = r"$x^2_i$"
    for ismath in (False, True, False):
        got = _Renderer(10, 10, 110).get_text_width_height_descent(s, prop, ismath)
        assert got == RendererAgg(10, 10, 110).get_text_width_height_descent(s, prop, ismath)
