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
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert "show" in text and "visibility" in text
    with pytest.raises(SystemExit):
        main(["show", "--help"])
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
