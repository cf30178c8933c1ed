"""Writing output files atomically, and only where the user said.

Every file visplan writes (reports, pictures, frames, summaries, region files) goes through
here: the bytes are written to a temporary file beside the target and renamed over it
(:func:`os.replace`, atomic on POSIX and Windows), so a full disk, a crash or a signal leaves
either the old file or the new one, never a truncated one. A failure is an
:class:`OutputError` that names the file and the reason; the temporary file is removed.

:func:`inside` joins a name given by a file or a user (a scenario's name, a run's folder) to an
output folder and refuses anything that would leave it.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from pathlib import Path
from typing import Any

from visplan.errors import VisplanError

__all__ = [
    "FIGURE_SUFFIXES",
    "OutputError",
    "inside",
    "save_figure",
    "write_bytes",
    "write_png",
    "write_text",
]

#: File endings a matplotlib figure can be saved with here (Agg back end).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


class OutputError(VisplanError, OSError):
    """An output file or folder could not be written: the message names it and the reason."""


def _umask() -> int:
    """The process's file-creation mask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    Parameters
    ----------
    path
        The file to write; its folder must exist.
    data
        The whole content.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputError
        The folder is missing or not writable, the path is a folder, the disk is full...; what
        was at ``path`` before is left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> write_bytes(d / "a.txt", b"hi").read_bytes()
    b'hi'
    >>> write_bytes(d / "missing" / "a.txt", b"hi")
    Traceback (most recent call last):
    ...
    visplan.atomic.OutputError: cannot write ...missing/a.txt: the folder ...missing does not exist
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise OutputError(f"cannot write {target}: it is a folder")
    if not folder.is_dir():
        raise OutputError(f"cannot write {target}: the folder {folder} does not exist")
    fd = -1
    tmp = ""
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
        # mkstemp makes the file private (0600): give it the mode any new file would get.
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fd = -1
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
        tmp = ""
    except OSError as exc:
        raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
    finally:
        if fd >= 0:
            os.close(fd)
        if tmp:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return target


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`write_bytes`."""
    return write_bytes(path, text.encode("utf-8"))


def save_figure(fig: Any, path: str | Path, **savefig: Any) -> Path:
    """Save a matplotlib figure atomically; the format comes from the file's ending.

    Raises
    ------
    OutputError
        An ending not in :data:`FIGURE_SUFFIXES`, or the file cannot be written.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in FIGURE_SUFFIXES:
        raise OutputError(
            f"cannot write {target}: unknown picture ending {suffix or '(none)'!r} "
            f"(use one of {', '.join(FIGURE_SUFFIXES)})"
        )
    buf = io.BytesIO()
    fig.savefig(buf, format=suffix[1:], **savefig)
    return write_bytes(target, buf.getvalue())


def write_png(path: str | Path, image: Any) -> Path:
    """Write an ``(H, W, 3)`` RGB (or ``(H, W)`` gray) uint8 image as a PNG, atomically."""
    import cv2
    import numpy as np

    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", img)
    if not ok:  # pragma: no cover - only for arrays cv2 cannot encode
        raise OutputError(f"cannot write {path}: the image could not be encoded as PNG")
    return write_bytes(path, buf.tobytes())


def inside(root: str | Path, name: str) -> Path:
    """``root / name``, refusing a ``name`` that would leave ``root``.

    ``name`` comes from a file or a user (a scenario's name used as a folder): an absolute
    path, ``..``, a path separator, or a name that resolves outside ``root`` (through a
    symbolic link) is an :class:`OutputError`.

    Examples
    --------
    >>> inside("runs", "lab-west").as_posix()
    'runs/lab-west'
    >>> inside("runs", "../x")
    Traceback (most recent call last):
    ...
    visplan.atomic.OutputError: '../x' is not a plain name for a folder under runs
    """
    root_path = Path(root)
    bad = (
        not name
        or name in (".", "..")
        or "/" in name
        or "\\" in name
        or "\x00" in name
        or Path(name).is_absolute()
    )
    if bad:
        raise OutputError(f"{name!r:.80} is not a plain name for a folder under {root_path}")
    out = root_path / name
    try:
        resolved = out.resolve()
        base = root_path.resolve()
    except OSError as exc:  # pragma: no cover - a loop of links
        raise OutputError(f"cannot resolve {out}: {exc}") from None
    if resolved != base and base not in resolved.parents:
        raise OutputError(f"{out} leads outside {root_path}")
    return out
