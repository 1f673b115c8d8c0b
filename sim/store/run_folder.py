"""The run folder: where one run writes its checkpoint and outputs, locked while it does, and
refused when it is a file, lies under a file, cannot be written, is in use, or holds another
scene's run or files that are not a run (unless ``force``).
"""
from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

from .checkpoint import FRAMES, JOURNAL, JOURNAL_FORMAT, LEGACY_CHECKPOINTS, Checkpoint
from .files import TEMP_MARK, EntryError, FileRefused, is_temp_file, read_regular, remove_temp_files
from .journal import read_records


OUTPUTS = ("steps.csv", "trajectory.xyz", "summary.json")  # summary.json last: it lists the others
LOCK = ".vacfrac.lock"
#: the cap of a summary.json read for the scene key of a folder's run
SUMMARY_MAX_BYTES = 2 ** 30


def safe_filename(name: str, fallback: str = "scene") -> str:
    """``name`` as one safe path component: characters other than letters, digits and ``._+-``
    become ``_``, leading dots are dropped (no hidden files, no ``..``), at most 64 characters."""
    s = re.sub(r"[^A-Za-z0-9._+-]", "_", str(name)).lstrip(".")[:64]
    return s or fallback


class RunFolderError(ValueError):
    """An output folder that cannot take this run (one line)."""


RUN_FILES = (JOURNAL,) + LEGACY_CHECKPOINTS + OUTPUTS
#: the temporary files of older versions' writes of a run file (``.NAME.<8 random>.tmp``)
_LEGACY_TEMP = re.compile(r"\.(checkpoint\.npz|steps\.csv|trajectory\.xyz|summary\.json)"
                          r"\.[a-z0-9_]{8}\.tmp")


def _own_temp(name: str) -> bool:
    """A temporary file of a write of the suite's cut short (this version's or an older one's)."""
    return is_temp_file(name) or bool(_LEGACY_TEMP.fullmatch(name))


def journal_key(path) -> str | None:
    """The scene key of the journal at ``path`` (its checksum-verified head, any code version), or
    None when there is no readable journal there."""
    try:
        raw = read_regular(path, 2 ** 62, "checkpoint", missing_ok=True, limit=2 ** 16)
        records, _ = read_records(raw or b"", path, 2 ** 16, max_records=1)
    except (FileRefused, EntryError):
        return None
    head = records[0].meta if records else None
    if isinstance(head, dict) and head.get("format") == JOURNAL_FORMAT and isinstance(
            head.get("key"), str):
        return head["key"]
    return None


def _folder_key(folder: Path):
    """The scene key of the run stored in ``folder`` (from its checkpoint, else its summary.json),
    "unreadable" when run files are there but neither says, or None when there are no run files."""
    if not any((folder / n).exists() or (folder / n).is_symlink() for n in RUN_FILES):
        return None
    key = journal_key(folder / JOURNAL)
    if key is None:
        try:
            raw = read_regular(folder / "summary.json", SUMMARY_MAX_BYTES, "run summary")
            key = json.loads(raw)["scene_key"]
        except Exception:  # missing, unreadable, not JSON, not a summary: nothing to trust
            key = None
    return key if isinstance(key, str) else "unreadable"


def check_out_folder(folder) -> None:
    """Refuse an output folder that is a file, lies under a file or cannot be created or written
    (RunFolderError), before any work."""
    folder = Path(folder)
    if "\x00" in str(folder):
        raise RunFolderError(f"output folder {str(folder)!r}: a path cannot hold a NUL byte")
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"output folder {folder} is an existing file; give a folder")
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise RunFolderError(f"output folder {folder}: {probe} is a file, not a folder")
    try:  # a real write, not os.access: that says yes to root on a read-only mount
        with tempfile.TemporaryFile(dir=probe, prefix=f".probe{TEMP_MARK}{os.getpid()}-"):
            pass
    except OSError as exc:
        raise RunFolderError(f"output folder {folder}: {probe} is not writable "
                             f"({exc.strerror or exc})") from None


class FolderLock:
    """The exclusive lock of an output folder (``LOCK`` in it, the folder made if need be), held
    while one vacfrac command writes there: a run (:class:`RunFolder`) or a scan's table (``vacfrac
    sweep --out``). Entering it refuses (RunFolderError) a folder another command holds."""

    def __init__(self, folder):
        self.folder, self._fh = Path(folder), None

    def __enter__(self) -> "FolderLock":
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._fh = open(self.folder / LOCK, "a")
        except OSError as exc:
            raise RunFolderError(f"output folder {self.folder}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(self._fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._fh.close()
            raise RunFolderError(f"output folder {self.folder} is in use by another vacfrac run") from None
        return self

    def __exit__(self, *exc):
        if self._fh is not None:
            fcntl.flock(self._fh, fcntl.LOCK_UN)
            self._fh.close()
            self._fh = None
        return False


class RunFolder:
    """The output folder of one scene's run, held (an exclusive lock) while the run writes there.

    Entering it refuses (RunFolderError, before any work) a folder that is a file, lies under a
    file, is not writable, is in use by another run, holds another scene's run or files that are
    not a run; with ``force`` the old run's files are removed instead (the run starts afresh) and
    foreign files are left alone. A folder holding this scene's run is resumed from its checkpoint.
    """

    def __init__(self, folder, scene, *, force=False, restart=None):
        self.folder, self.scene, self.force, self.restart = Path(folder), scene, force, restart
        self._lock = None

    def __enter__(self) -> "RunFolder":
        check_out_folder(self.folder)
        if self.folder.is_dir():  # refuse before writing anything there (checked again, locked)
            self._claim(dry=True)
        self._lock = FolderLock(self.folder).__enter__()
        try:
            self._claim()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _claim(self, dry=False):
        """Refuse a folder this run cannot take (see the class); when ``dry`` is False (the lock
        is held: no other vacfrac run writes here) remove the suite's temporary files left by a
        write cut short, and with ``force`` the old run's files."""
        if not dry:
            remove_temp_files(self.folder, _own_temp)
        key = _folder_key(self.folder)
        hint = "give another output folder or add --force to replace it"
        frames = self.folder / FRAMES  # an older version's frames: its first save cut short
        old_frames = frames.is_dir() and not frames.is_symlink()
        if key is None:
            foreign = [p.name for p in self.folder.iterdir()
                       if p.name != LOCK and not _own_temp(p.name) and not (
                           p.name == FRAMES and old_frames)]
            if foreign and not self.force:
                raise RunFolderError(f"output folder {self.folder} is not empty and holds no vacfrac "
                                     f"run ({len(foreign)} entries); {hint}")
            if old_frames and not dry:
                shutil.rmtree(frames)
            return
        if self.force and not dry:
            for n in RUN_FILES:
                (self.folder / n).unlink(missing_ok=True)
            if old_frames:
                shutil.rmtree(frames)
        elif key != self.scene.key() and not self.force:
            what = ("an unreadable run (or one of an older version)" if key == "unreadable"
                    else f"the run of another scene (key {key})")
            raise RunFolderError(f"output folder {self.folder} holds {what}; {hint}")

    def checkpoint(self) -> Checkpoint:
        return Checkpoint(self.folder, self.scene, restart=self.restart)

    def __exit__(self, *exc):
        if self._lock is not None:
            self._lock.__exit__()
            self._lock = None
        return False
