"""A sweep's output folder: what may be written there, what an earlier sweep left, what to keep.

Layout under the folder ``OUT`` the user names (``-o``); nothing is written anywhere else::

    OUT/sweep.json                      this folder's marker: the sweep's spec, version, state
    OUT/summary.jsonl                   one row per finished run, appended as runs finish
    OUT/summary.json, .csv, .png        the summary, written when the sweep ends or is stopped
    OUT/<scenario name>/seed-<n>/       report.json, map.png, frames (as ``visplan run``)
    OUT/<scenario name>/seed-<n>/sweep-run.json
                                        the run's provenance: scenario digest, visplan version,
                                        attempts and why earlier ones were lost, the node, and its
                                        summary row; written last, so its presence means the
                                        run's files are complete
    OUT/.staging/                       local workers' temporary run folders (removed at the end)

Every file is written atomically (:mod:`visplan.atomic`), and every name that comes from a file
(a scenario's ``name:``, a file a worker sent back) is joined with :func:`visplan.atomic.inside`.

An ``OUT`` that holds an earlier sweep (``sweep.json``) is refused, unless ``resume`` (keep each
run whose report and provenance exist, whose scenario and scene files are unchanged, of the same
visplan version, and that was not interrupted; run the rest) or ``overwrite`` (remove the earlier
sweep's run folders and summary first). A non-empty ``OUT`` that is not a sweep's is always
refused: a sweep never removes files it did not write.
"""

from __future__ import annotations

import json
import shutil
from importlib import metadata
from pathlib import Path
from typing import Any

from visplan.atomic import OutputError, inside, write_bytes, write_text

__all__ = [
    "MANIFEST",
    "MODES",
    "PROVENANCE",
    "SweepFolder",
    "project_version",
]

MANIFEST = "sweep.json"
PROVENANCE = "sweep-run.json"
JOURNAL = "summary.jsonl"
SUMMARY_FILES = ("summary.json", "summary.csv", "summary.png")
STAGING = ".staging"

#: What to do with an output folder that holds an earlier sweep.
MODES = ("new", "resume", "overwrite")


def project_version() -> str:
    """The installed visplan's version (a run is kept by ``--resume`` only under the same)."""
    try:
        return metadata.version("visplan")
    except metadata.PackageNotFoundError:  # pragma: no cover - a source tree on sys.path
        from visplan import __version__

        return __version__


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


class SweepFolder:
    """The output folder of one sweep; see the module docstring.

    Parameters
    ----------
    out : Path
        The folder (created if missing, with its parents).
    mode : str
        One of :data:`MODES`.

    Raises
    ------
    OutputError
        The folder cannot be created, is a file, holds an earlier sweep and ``mode`` is
        ``"new"``, or holds files that are not a sweep's.
    """

    def __init__(self, out: Path, mode: str = "new") -> None:
        if mode not in MODES:
            raise OutputError(f"sweep: mode {mode!r} is not one of {', '.join(MODES)}")
        self.out = Path(out)
        self.mode = mode
        self.version = project_version()
        if self.out.exists() and not self.out.is_dir():
            raise OutputError(f"{self.out}: the output folder is a file")
        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create {self.out}: {exc.strerror or exc}") from None
        earlier = _read_json(self.out / MANIFEST)
        entries = [p.name for p in self.out.iterdir()]
        if (self.out / MANIFEST).exists():
            if mode == "new":
                raise OutputError(
                    f"{self.out} holds an earlier sweep: add --resume to complete it, "
                    "--overwrite to replace it, or choose another folder with -o"
                )
            if mode == "overwrite":
                self._remove_earlier(earlier)
        elif entries:
            shown = ", ".join(sorted(entries)[:3])
            raise OutputError(
                f"{self.out} is not empty and holds no sweep ({shown}...): choose a new or "
                "empty folder with -o (a sweep never removes files it did not write)"
            )
        self.staging = self.out / STAGING

    def _remove_earlier(self, manifest: Any) -> None:
        """Remove what an earlier sweep wrote (its run folders as its manifest lists them)."""
        names = manifest.get("names", []) if isinstance(manifest, dict) else []
        for name in names if isinstance(names, list) else []:
            if not isinstance(name, str):
                continue
            try:
                folder = inside(self.out, name)
            except OutputError:
                continue  # a manifest edited by hand: never follow it out of OUT
            if folder.is_dir():
                for run in folder.glob("seed-*"):
                    if run.is_dir() and not run.is_symlink():
                        shutil.rmtree(run)
                if not any(folder.iterdir()):
                    folder.rmdir()
        for f in (*SUMMARY_FILES, JOURNAL, MANIFEST):
            (self.out / f).unlink(missing_ok=True)
        shutil.rmtree(self.out / STAGING, ignore_errors=True)

    # -- paths ------------------------------------------------------------------------------

    def run_dir(self, name: str, seed: int) -> Path:
        """``OUT/<name>/seed-<seed>`` (``name`` checked to be a plain folder name)."""
        return inside(inside(self.out, name), f"seed-{int(seed)}")

    @property
    def journal(self) -> Path:
        """``OUT/summary.jsonl``."""
        return self.out / JOURNAL

    # -- the manifest -----------------------------------------------------------------------

    def write_manifest(self, spec: dict[str, Any], names: list[str], state: str) -> None:
        """``OUT/sweep.json``: the spec, the scenario names (the run folders' parents), the
        version and ``state`` (``running``, ``done``, ``interrupted``)."""
        doc = {"format": 1, "version": self.version, "state": state, "names": names, "spec": spec}
        write_text(self.out / MANIFEST, json.dumps(doc, indent=2))

    # -- runs -------------------------------------------------------------------------------

    def kept_row(self, name: str, seed: int, sha256: str) -> dict[str, Any] | None:
        """With ``resume``: the summary row of a finished earlier run of the same scenario
        files and version, or None (the run is to be done)."""
        if self.mode != "resume":
            return None
        folder = self.run_dir(name, seed)
        prov = _read_json(folder / PROVENANCE)
        if not isinstance(prov, dict) or not (folder / "report.json").is_file():
            return None
        row = prov.get("row")
        same = (
            prov.get("scenario") == name
            and prov.get("seed") == seed
            and prov.get("scenario_sha256") == sha256
            and prov.get("version") == self.version
            and isinstance(row, dict)
            and row.get("outcome") != "interrupted"
        )
        return dict(row) if same and isinstance(row, dict) else None

    def write_run(
        self,
        name: str,
        seed: int,
        files: tuple[tuple[str, bytes], ...],
        provenance: dict[str, Any],
    ) -> Path:
        """Replace the run's folder content with ``files``, then write its provenance (last:
        its presence marks a complete run). Pictures first, ``report.json`` after them."""
        folder = self.run_dir(name, seed)
        if folder.is_dir() and not folder.is_symlink():
            shutil.rmtree(folder)  # an earlier attempt's frames must not mix with this run's
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create {folder}: {exc.strerror or exc}") from None
        ordered = sorted(files, key=lambda f: f[0] == "report.json")
        for file_name, data in ordered:
            write_bytes(inside(folder, file_name), data)
        write_text(folder / PROVENANCE, json.dumps(provenance, indent=1))
        return folder

    def finish(self) -> None:
        """Remove the local workers' staging folder."""
        shutil.rmtree(self.staging, ignore_errors=True)
