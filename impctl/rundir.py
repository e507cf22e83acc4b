"""A results folder owned by one run at a time, never mixing the files of two runs.

:class:`RunDirectory` (a context manager) around everything a run writes:

* **lock**: ``.impctl.lock`` in the folder, held with ``flock`` for the whole run (released by the
  kernel if the process dies, so a crashed run never blocks the folder); a second run into the
  same folder is refused with the PID of the holder;
* **no stale outputs**: the previous run's files are removed before anything is written. They are
  known from the manifest ``.impctl-run.json`` that every run leaves (its files by name); a run
  that died before writing its final manifest, or a results folder from an older impctl, is
  cleaned by the output names impctl writes (``summary.json``, ``trajectory.npz``, ``*.png``, ...).
  Files impctl did not write are never touched;
* **inputs are protected**: a file the run reads (a log, a model file) that is one of the outputs
  it is about to write or remove is refused before anything happens (``impctl identify
  DIR/training_data.npz --out DIR`` would overwrite its own input).

The manifest says ``"status": "running"`` while the run writes and lists the files at the end.

``adding=True`` (``impctl plot DIR``) takes the same lock to add files to a finished run's
folder: nothing is removed, and the manifest keeps the run's files and status with the new
files added.
"""

from __future__ import annotations

import fcntl
import fnmatch
import json
import os
import time
from pathlib import Path

from .exceptions import ImpctlError

LOCK_NAME = ".impctl.lock"
MANIFEST_NAME = ".impctl-run.json"

RUN_OUTPUTS = ("summary.json", "trajectory.npz", "viewer.html", "*.png")
"""Names (glob patterns) of the files ``impctl run`` writes into a results folder."""
IDENTIFY_OUTPUTS = (
    "summary.json",
    "identified_parameters.yaml",
    "model.yaml",
    "validation.md",
    "validation.json",
    "training_data.npz",
    "validation_data.npz",
    "*.png",
)
"""Names (glob patterns) of the files ``impctl identify`` writes into a results folder."""
_TEMPORARY = ".*.tmp"  # atomic writes in progress when a run died


class RunDirectory:
    """Own ``path`` for one run (see the module docstring).

    Args:
        path: the results folder (created with its parents).
        outputs: glob patterns of the files this run writes (:data:`RUN_OUTPUTS`, ...).
        inputs: files the run reads; refused when they would be overwritten or removed.
        adding: add files to the run already in the folder (nothing removed; its manifest's
            files and status kept).
    """

    def __init__(self, path: str | Path, *, outputs=RUN_OUTPUTS, inputs=(), adding: bool = False):
        self.path = Path(path)
        self.outputs = tuple(outputs)
        self.inputs = [Path(p) for p in inputs if p]
        self.adding = adding
        self.run_id = f"{os.getpid()}-{time.time_ns():x}"
        self._fd: int | None = None
        self.written: set[str] = set()
        self._kept_status: str | None = None

    # -- context manager ---------------------------------------------------------------------------
    def __enter__(self) -> RunDirectory:
        self.acquire()
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.release(completed=exc_type is None)

    # -- ownership -----------------------------------------------------------------------------------
    def acquire(self) -> None:
        path = self.path
        if path.exists() and not path.is_dir():
            raise ImpctlError(f"results folder {path} exists and is not a folder; choose another --out")
        path.mkdir(parents=True, exist_ok=True)
        self._check_inputs()
        fd = os.open(path / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 64).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            raise ImpctlError(
                f"results folder {path} is in use by another impctl run (PID {holder}); "
                "wait for it to finish or choose another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        try:
            if self.adding:
                self._adopt_previous()
            else:
                self._remove_stale()
                self._write_manifest("running")
        except BaseException:
            self._unlock()
            raise

    def release(self, *, completed: bool = True) -> None:
        """Write the final manifest (``status``: ``complete`` or ``incomplete``) and unlock."""
        if self._fd is None:
            return
        try:
            if self._kept_status is not None:
                # adding files failed mid-way: "incomplete" makes the next run clean by output names
                self._write_manifest(self._kept_status if completed else "incomplete")
            else:
                self._write_manifest("complete" if completed else "incomplete")
        finally:
            self._unlock()

    def record(self, *paths) -> None:
        """Name files this run wrote (inside the folder) in the manifest."""
        for p in paths:
            p = Path(p)
            if p.parent.resolve() == self.path.resolve():
                self.written.add(p.name)

    # -- internals -----------------------------------------------------------------------------------
    def _unlock(self) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_UN)
            finally:
                os.close(fd)

    def _is_output(self, name: str) -> bool:
        return any(fnmatch.fnmatchcase(name, pat) for pat in self.outputs)

    def _check_inputs(self) -> None:
        here = self.path.resolve()
        for p in self.inputs:
            try:
                rp = p.resolve()
            except OSError:
                continue
            if rp.parent == here and (self._is_output(rp.name) or rp.name in self._previous_files()):
                raise ImpctlError(
                    f"the input {p} is in the results folder {self.path} and is one of the files this run "
                    "writes or replaces; copy it elsewhere or choose another --out"
                )

    def _read_manifest(self) -> dict | None:
        try:
            doc = json.loads((self.path / MANIFEST_NAME).read_text())
        except (OSError, ValueError, UnicodeDecodeError):
            return None
        return doc if isinstance(doc, dict) else None

    def _previous_files(self) -> set[str]:
        doc = self._read_manifest()
        files = doc.get("files") if doc else None
        if not isinstance(files, list):
            return set()
        # plain names only: a manifest never makes impctl remove anything outside the folder
        return {f for f in files if isinstance(f, str) and f and "/" not in f and f not in (".", "..")}

    def _adopt_previous(self) -> None:
        """``adding``: the files and status of the run in the folder are kept in the manifest (a
        folder from an impctl without manifests: its files with output names)."""
        doc = self._read_manifest()
        if doc is not None:
            self.written |= self._previous_files()
            if isinstance(doc.get("run_id"), str):
                self.run_id = doc["run_id"]  # still that run's folder
            status = doc.get("status")
            self._kept_status = status if isinstance(status, str) else "incomplete"
        else:
            self.written |= {e.name for e in self.path.iterdir() if e.is_file() and self._is_output(e.name)}
            self._kept_status = "complete"

    def _remove_stale(self) -> None:
        doc = self._read_manifest()
        stale = self._previous_files()
        complete = doc is not None and doc.get("status") == "complete"
        if not complete and (doc is not None or (self.path / "summary.json").exists()):
            # a run that died mid-way, or a folder from an impctl without manifests: known names
            for entry in self.path.iterdir():
                if self._is_output(entry.name) or fnmatch.fnmatchcase(entry.name, _TEMPORARY):
                    stale.add(entry.name)
        for name in sorted(stale):
            target = self.path / name
            if target.is_symlink() or target.is_file():
                target.unlink()

    def _write_manifest(self, status: str) -> None:
        from .trajectory import atomic_write_text

        doc = {
            "format": "impctl-run-manifest",
            "run_id": self.run_id,
            "pid": os.getpid(),
            "status": status,
            "files": sorted(self.written),
        }
        atomic_write_text(self.path / MANIFEST_NAME, json.dumps(doc, indent=2) + "\n")
