"""sim.report.FrameKeeper: frames kept during a run are written with the report's files.

Oracles: the PNG read back with OpenCV, pixel for pixel against the frame with its marks drawn
here by hand (an orange crop, a green box, a red cross at the anchor), and the folder's listing.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sim.report import FrameKeeper


def _frame(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 200, (24, 32, 3), dtype=np.uint8)


def _read(path) -> np.ndarray:
    return cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def test_frames_are_written_when_the_files_are_and_show_their_marks(tmp_path):
    keeper = FrameKeeper(tmp_path)
    a, b = _frame(1), _frame(2)
    keeper.save("frame-a.png", a)
    keeper.save("frame-b.png", b, crop=(2, 3, 20, 15), box=(5, 6, 10, 12), pixel=(7.4, 9.6))
    assert keeper.saved == ["frame-a.png", "frame-b.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing written during the run
    keeper.write()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame-a.png", "frame-b.png"]
    np.testing.assert_array_equal(_read(tmp_path / "frame-a.png"), a)
    want = b.copy()
    want[3, 2:20] = want[14, 2:20] = want[3:15, 2] = want[3:15, 19] = (255, 200, 0)  # crop
    want[6, 5:10] = want[11, 5:10] = want[6:12, 5] = want[6:12, 9] = (0, 220, 0)  # box
    want[9, 4:11] = want[6:13, 7] = (255, 0, 0)  # a cross of 7 px at (7, 9)
    np.testing.assert_array_equal(_read(tmp_path / "frame-b.png"), want)
    keeper.write()  # nothing left to write: the files stay as they are
    assert keeper.saved == ["frame-a.png", "frame-b.png"]


def test_the_frames_kept_are_the_ones_given_even_if_the_caller_goes_on(tmp_path):
    keeper = FrameKeeper(tmp_path, keep=2)
    for i in range(5):
        keeper.add(float(i), _frame(10 + i), (0, 0, 32, 24))
    keeper.save_detection((1, 1, 5, 5), (3.0, 3.0))
    keeper.write()
    assert keeper.saved == ["frame-before-1.png", "frame-detection.png"]
    # The detection frame is the last one added, the one before it the one before.
    got = _read(tmp_path / "frame-before-1.png")
    assert (got[1:23, 1:31] == _frame(13)[1:23, 1:31]).all()


def test_a_frame_that_cannot_be_written_is_not_listed(tmp_path):
    keeper = FrameKeeper(tmp_path / "missing" / "folder")
    (tmp_path / "missing").write_text("a file where the folder should be")
    keeper.save("frame-a.png", _frame(1))
    keeper.save("frame-b.png", _frame(2))
    with pytest.raises(Exception):  # noqa: B017 (the OS's error, whichever it is)
        keeper.write()
    assert keeper.saved == []
