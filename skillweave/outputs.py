"""How every output file is written, and the folder of one run.

:func:`write_atomic` writes a file through a temporary file in the same folder, ``fsync`` and
``os.replace``: a reader sees the old file or the whole new one, never a part, and a crash leaves
no half-written file (at most a hidden ``.NAME.*.tmp``). Certificates, diagnoses, figures
(:func:`save_figure`), the DFA drawing, reports, ``skills.toml``, skill files and the batch
runner's files all go through it.

:func:`folder_lock` holds an advisory ``flock`` on ``DIR/.lock`` for the time of a run (released
by the kernel when the process dies); a second run into the same folder is refused.

:class:`RunFolder` is an ``--out`` folder that holds one run: it is checked for writability
before any work (:meth:`RunFolder.hold`, which also takes the lock), and when the run starts
writing (:meth:`RunFolder.begin`) the files the earlier run listed in its manifest
(``.skillweave-run``) are removed; every file written while it is open is listed in the new
manifest *before* it is renamed into place, so an interrupted run is cleaned up by the next one.
The manifest's names are only ever plain file names inside the folder (a name with a separator,
``..`` or a hidden name is ignored): no path is taken from it.
"""

from __future__ import annotations

import contextlib
import contextvars
import fcntl
import io
import json
import os
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from skillweave._core import SkillweaveError

MANIFEST = ".skillweave-run"
"""The manifest (JSON: ``files``, ``complete``) of the run an ``--out`` folder holds; no
``.json`` suffix, so that a glob for the folder's documents does not pick it."""

LOCK = ".lock"
"""The lock file of a folder being written by a run."""


class OutputError(SkillweaveError):
    """An output folder that cannot be written: it is a file, under a file, not writable, or
    another run is writing into it. The message names the folder."""


_ACTIVE: contextvars.ContextVar[RunFolder | None] = contextvars.ContextVar(
    "skillweave_run_folder", default=None
)


def write_atomic(path: str | os.PathLike[str], data: str | bytes | Callable[[Path], None]) -> Path:
    """Writes ``data`` (text, bytes, or a function that writes the temporary path it is given) to
    ``path`` through a temporary file in the same folder, ``fsync`` and ``os.replace``. Within a
    :meth:`RunFolder.writing` block a file of that folder is listed in its manifest first."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    run = _ACTIVE.get()
    if run is not None:
        run.record(out)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        if callable(data):
            data(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        else:
            with open(tmp, "wb") as f:
                f.write(data.encode() if isinstance(data, str) else data)
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out


def save_figure(fig: Any, path: str | os.PathLike[str], **savefig: Any) -> Path:
    """Saves a matplotlib figure atomically (its format from the file's suffix)."""
    p = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=p.suffix.lstrip(".") or "png", **savefig)
    return write_atomic(p, buf.getvalue())


def _describe(err: OSError) -> str:
    return err.strerror or type(err).__name__


def writable_folder(path: str | os.PathLike[str], what: str = "--out") -> Path:
    """Creates ``path`` (and its parents) when missing and checks that a file can be created in
    it; :class:`OutputError` naming it when it is a file, under a file or not writable."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{what} {p}: exists and is not a folder")
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"{what} {p}: {parent} is a file, not a folder")
            break
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / f".write-probe.{os.getpid()}.{threading.get_ident()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise OutputError(f"{what} {p}: not writable ({_describe(e)})") from None
    return p


@contextlib.contextmanager
def folder_lock(
    root: str | os.PathLike[str], refusal: Callable[[Path], Exception]
) -> Iterator[None]:
    """Holds ``root/.lock`` (an advisory ``flock``) for a run; raises ``refusal(root)`` when
    another process holds it."""
    folder = Path(root)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / LOCK, "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise refusal(folder) from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _plain_name(name: Any) -> bool:
    return (
        isinstance(name, str)
        and name not in ("", ".", "..", MANIFEST, LOCK)
        and not name.startswith(".")
        and "/" not in name
        and "\\" not in name
        and "\0" not in name
    )


class RunFolder:
    """An output folder holding one run (module docs)."""

    def __init__(self, root: str | os.PathLike[str], what: str = "--out") -> None:
        self.root = Path(root)
        self.what = what
        self.files: list[str] = []
        self._begun = False
        self._token: contextvars.Token[RunFolder | None] | None = None

    @contextlib.contextmanager
    def hold(self) -> Iterator[RunFolder]:
        """Checks the folder is writable and holds its lock for the run (:class:`OutputError`
        when another run holds it); the manifest is marked complete when the run ends well, and a
        folder it created is removed again when the run ends before writing anything."""
        created = not self.root.exists()
        writable_folder(self.root, self.what)

        def refusal(folder: Path) -> OutputError:
            return OutputError(
                f"{self.what} {folder}: another run is writing into this folder (it holds "
                f"{folder / LOCK}); wait for it or give another {self.what}"
            )

        try:
            with folder_lock(self.root, refusal):
                try:
                    yield self
                finally:
                    if self._token is not None:
                        _ACTIVE.reset(self._token)
                        self._token = None
                if self._begun:
                    self._write_manifest(complete=True)
        finally:
            if created and not self._begun:  # a run that wrote nothing leaves no folder behind
                (self.root / LOCK).unlink(missing_ok=True)
                with contextlib.suppress(OSError):
                    self.root.rmdir()

    def previous(self) -> list[str]:
        """The plain file names the earlier run's manifest lists (none when it is unreadable)."""
        try:
            data = json.loads((self.root / MANIFEST).read_text())
        except (OSError, ValueError):
            return []
        names = data.get("files") if isinstance(data, dict) else None
        return [n for n in names if _plain_name(n)] if isinstance(names, list) else []

    def _write_manifest(self, complete: bool) -> None:
        text = json.dumps({"files": self.files, "complete": complete}, indent=2)
        token = _ACTIVE.set(None)
        try:
            write_atomic(self.root / MANIFEST, text)
        finally:
            _ACTIVE.reset(token)

    def record(self, path: Path) -> None:
        """Lists ``path`` in the manifest when it is a file of this folder."""
        if path.parent.resolve() != self.root.resolve() or path.name in self.files:
            return
        if not _plain_name(path.name):
            return
        self.files.append(path.name)
        self._write_manifest(complete=False)

    def begin(self) -> Path:
        """Starts writing (within :meth:`hold`): removes the files the earlier run's manifest
        lists, then lists every file :func:`write_atomic` writes into the folder until the hold
        ends. Returns the folder."""
        for name in self.previous():
            p = self.root / name
            if p.is_symlink() or p.is_file():
                p.unlink(missing_ok=True)
        for stale in self.root.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        self.files = []
        self._write_manifest(complete=False)
        self._begun = True
        self._token = _ACTIVE.set(self)
        return self.root
