"""visplan.atomic: files are replaced whole or not at all, and names stay under their folder."""

from __future__ import annotations

import errno
import os

import pytest

from visplan.atomic import OutputError, inside, save_figure, write_bytes, write_png, write_text


def test_write_replaces_whole_file(tmp_path) -> None:
    f = tmp_path / "r.json"
    write_text(f, "old")
    write_text(f, "new content")
    assert f.read_text() == "new content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]


def test_failed_write_keeps_old_file_and_leaves_no_temporary(tmp_path, monkeypatch) -> None:
    f = tmp_path / "report.json"
    f.write_text("the old report")
    real_fdopen = os.fdopen

    class FullDisk:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

        def flush(self):
            pass

        def fileno(self):
            return self.fh.fileno()

    monkeypatch.setattr(os, "fdopen", lambda fd, mode: FullDisk(real_fdopen(fd, mode)))
    with pytest.raises(OutputError, match=r"report\.json: No space left on device"):
        write_text(f, "a new report that does not fit")
    assert f.read_text() == "the old report"
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]


def test_missing_folder_and_folder_target(tmp_path) -> None:
    with pytest.raises(OutputError, match="does not exist"):
        write_bytes(tmp_path / "nope" / "a.bin", b"x")
    with pytest.raises(OutputError, match="is a folder"):
        write_bytes(tmp_path, b"x")


def test_unwritable_folder(tmp_path) -> None:
    if os.geteuid() == 0:
        # root writes through permissions: use a path under a file instead (ENOTDIR)
        f = tmp_path / "plain"
        f.write_text("")
        with pytest.raises(OutputError):
            write_bytes(f / "a.bin", b"x")
        return
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="Permission denied"):
            write_bytes(ro / "a.bin", b"x")
    finally:
        ro.chmod(0o700)


def test_figure_suffixes(tmp_path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(1, 1))
    try:
        with pytest.raises(OutputError, match=r"unknown picture ending '\(none\)'"):
            save_figure(fig, tmp_path / "noext")
        with pytest.raises(OutputError, match=r"'\.jpg'.*\.png, \.svg, \.pdf"):
            save_figure(fig, tmp_path / "a.jpg")
        out = save_figure(fig, tmp_path / "a.png")
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    finally:
        plt.close(fig)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_png_roundtrip(tmp_path) -> None:
    import cv2
    import numpy as np

    img = np.zeros((4, 5, 3), np.uint8)
    img[1, 2] = (255, 0, 0)  # red in RGB
    write_png(tmp_path / "f.png", img)
    back = cv2.cvtColor(cv2.imread(str(tmp_path / "f.png")), cv2.COLOR_BGR2RGB)
    assert (back == img).all()


@pytest.mark.parametrize("name", ["..", ".", "", "../x", "a/b", "/abs", "a\\b", "x\x00y"])
def test_inside_refuses_names_that_leave(tmp_path, name) -> None:
    with pytest.raises(OutputError):
        inside(tmp_path, name)


def test_inside_refuses_a_link_out(tmp_path) -> None:
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "link").symlink_to(tmp_path)
    with pytest.raises(OutputError, match="leads outside"):
        inside(tmp_path / "out", "link")
    assert inside(tmp_path / "out", "lab-west") == tmp_path / "out" / "lab-west"


def test_written_files_get_the_usual_mode(tmp_path) -> None:
    old = os.umask(0o022)
    try:
        f = write_text(tmp_path / "r.json", "x")
        assert f.stat().st_mode & 0o777 == 0o644
    finally:
        os.umask(old)
