"""Writing outputs where they cannot go: every command answers with a clean exit-2 message that
names the file and the reason (and the allowed endings), writes nothing partial, keeps what was
there, and `plan` still prints the plan it computed. A reader that goes away (`| head`) ends the
command quietly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from visplan.cli import main

GUARD_S = 300  # seconds: a hang guard only

PLAN = ["plan", "cornell_lab", "--start-pose", "tommy-east", "--goal", "doorway", "--no-ompl"]
ROBOT = "0.2,0 0,0.2 -0.2,0 0,-0.2"
COMMANDS = {
    "show": ["show", "cornell_lab"],
    "plan": PLAN,
    "region": ["region", "cornell_lab", "--target", "doorway"],
    "region-partial": ["region", "cornell_lab", "--target", "doorway", "--model", "partial"],
    "edr": [
        "edr", "cornell_lab", "--target-polygon", ROBOT, "--goal", "doorway",
        "--failure", "beside-door", "--resolution", "0.5",
    ],
}  # fmt: skip


def _unwritable(tmp_path: Path) -> Path:
    """A folder that exists but where no file can be made, even by root."""
    return Path("/proc/self")


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("case", ["missing-folder", "folder-itself", "unwritable", "no-ending"])
def test_write_failures_are_clean_messages(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, case: str
) -> None:
    target = {
        "missing-folder": tmp_path / "no" / "such" / "x.png",
        "folder-itself": tmp_path / "a-folder.png",
        "unwritable": _unwritable(tmp_path) / "x.png",
        "no-ending": tmp_path / "noext",
    }[case]
    if case == "folder-itself":
        target.mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([*COMMANDS[command], "-o", str(target)]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert "Traceback" not in err and str(target) in err
    assert err.startswith(f"visplan {command.split('-')[0]}: error: cannot write {target}")
    if case == "no-ending":
        assert "(no ending)" in err and ".png, .svg, .pdf" in err
    # Nothing written: not the file, not a temporary one, not `noext.png`.
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_plan_prints_its_plan_before_a_failed_write(
    capsys: pytest.CaptureFixture[str],
) -> None:
    target = "/proc/self/plan.png"
    assert main([*PLAN, "-o", target]) == 2
    captured = capsys.readouterr()
    assert "viewpoint  (" in captured.out and "motion     one-step" in captured.out
    assert f"cannot write {target}" in captured.err
    assert f"-> {target}" not in captured.out


def test_a_failed_write_keeps_the_previous_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A disk that fills up in the middle of the write: the old file stays whole."""
    import os

    out = tmp_path / "region.json"
    out.write_text("previous contents")

    def full_disk(fd: int) -> None:  # the data did not all reach the disk
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    code = main([*COMMANDS["region"], "-o", str(out)])
    monkeypatch.undo()
    assert code == 2
    err = capsys.readouterr().err
    assert f"cannot write {out}" in err and "No space left on device" in err
    assert out.read_text() == "previous contents"
    assert [p.name for p in tmp_path.iterdir()] == ["region.json"]


@pytest.mark.parametrize("command", ["plan", "region"])
def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path: Path, command: str) -> None:
    """`visplan plan ... | head -1`: the first line is read, then the pipe closes."""
    out = tmp_path / ("plan.json" if command == "plan" else "region.geojson")
    proc = subprocess.Popen(
        [sys.executable, "-m", "visplan.cli", *COMMANDS[command], "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before the first line
    err = proc.stderr.read().decode()
    code = proc.wait(timeout=GUARD_S)
    assert "Traceback" not in err and "BrokenPipeError" not in err and err == ""
    assert code == 141
    assert out.exists()  # the file was written before the terminal output


def test_outputs_written_whole_in_the_named_folder(tmp_path: Path) -> None:
    for command, ending in (("plan", ".json"), ("region", ".geojson"), ("show", ".svg")):
        out = tmp_path / f"{command}{ending}"
        assert main([*COMMANDS[command], "-o", str(out)]) == 0
        assert out.stat().st_size > 100
    # Only the named files: no temporary files left beside them.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json", "region.geojson", "show.svg"]
