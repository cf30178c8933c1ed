"""`visplan show` draws every shipped scene; the command line explains itself and fails cleanly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from visplan.cli import main


@pytest.mark.parametrize("scene", ["scenes/cornell_lab.yaml", "office", "warehouse"])
def test_show_renders(tmp_path: Path, scene: str, capsys: pytest.CaptureFixture[str]) -> None:
    import matplotlib.image

    out = tmp_path / "map.png"
    assert main(["show", scene, "-o", str(out)]) == 0
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 300 and image.shape[1] > 300
    # Not a blank canvas: furniture colours make many distinct pixel values.
    assert len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 20
    printed = capsys.readouterr().out
    assert "obstacles" in printed and str(out) in printed


def test_help_texts(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "show" in text and "visibility" in text
    assert main(["show", "--help"]) == 0
    text = capsys.readouterr().out
    assert "scale" in text and "bar" in text and "--output" in text


def test_bad_scene_is_a_clean_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nboundary: [[0, 0], [1, 0]]\n")
    assert main(["show", str(bad), "-o", str(tmp_path / "m.png")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "boundary" in err and "Traceback" not in err
    assert not (tmp_path / "m.png").exists()


def test_no_command_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "usage" in capsys.readouterr().out


@pytest.mark.parametrize("scene_name", ["cornell_lab", "office"])
def test_every_letter_of_every_furniture_label_is_visible(scene_name: str) -> None:
    """Once names ran white onto the white floor ("abinet-north", "ouc"). Oracle: the same map
    drawn without labels; in each label's box, every letter's columns must hold pixels that
    differ clearly from that map (a letter of the floor's colour would not)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from visplan.drawing.scene import draw_scene, new_figure
    from visplan.scene import load_scene

    scene = load_scene(scene_name)
    images = []
    labelled = None
    for labels in (False, True):
        fig, ax = new_figure(scene.environment.bounds)
        draw_scene(ax, scene, labels=labels, poses=False, regions=False)
        fig.canvas.draw()
        images.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(float) / 255.0)
        if labels:
            labelled = (fig, ax)
        else:
            plt.close(fig)
    assert labelled is not None
    fig, ax = labelled
    renderer = fig.canvas.get_renderer()
    height = images[0].shape[0]
    diff = np.abs(images[1] - images[0]).max(axis=-1) > 0.3
    names = {o.name for o in scene.obstacles}
    checked = 0
    for text in ax.texts:
        label = text.get_text()
        if label not in names:
            continue
        box = text.get_window_extent(renderer)
        x0, x1 = int(box.x0), int(box.x1) + 1
        y0, y1 = height - int(box.y1) - 1, height - int(box.y0) + 1
        cols = diff[max(y0, 0) : y1, max(x0, 0) : x1].any(axis=0)
        # Each letter's share of the box, from the widths of the label's prefixes.
        props = text.get_fontproperties()
        widths = [
            renderer.get_text_width_height_descent(label[:i], props, ismath=False)[0]
            for i in range(len(label) + 1)
        ]
        scale = (x1 - x0) / max(widths[-1], 1.0)
        seen = np.flatnonzero(cols)
        assert len(seen), (scene_name, label)
        # The first and the last letter are there (the lost ones were at the ends), and
        # (hinting moves glyphs by a pixel or three) nearly every letter in between.
        assert seen[0] <= widths[1] * scale + 1, (scene_name, label, "first letter")
        assert seen[-1] >= widths[-2] * scale - 5, (scene_name, label, "last letter")
        letters = [i for i, ch in enumerate(label) if ch not in " -"]
        shown = sum(
            bool(cols[max(int(widths[i] * scale) - 2, 0) : int(widths[i + 1] * scale) + 2].any())
            for i in letters
        )
        assert shown >= 0.9 * len(letters), (scene_name, label, shown, len(letters))
        checked += 1
    plt.close(fig)
    assert checked >= 10
