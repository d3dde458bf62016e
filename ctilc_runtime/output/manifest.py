"""Which files ctilc wrote into an output folder, so a rerun never leaves stale ones that look current.

:func:`claim` is called once per command on its ``--out`` folder before
anything is computed:

* a missing or empty folder is created and gets a manifest
  (:data:`MANIFEST_NAME`);
* a folder with a manifest is one ctilc wrote: every file the manifest
  lists is moved into the hidden :data:`PREVIOUS_NAME` subfolder (then the
  directories left empty are removed), so old ``trial_*.npz`` or a previous
  complete ``report.md`` cannot sit beside the new run's files.
  :func:`release` deletes them when the command wrote anything, and puts
  them back when it wrote nothing (bad input refused before any output);
* a non-empty folder without a manifest is refused (ctilc did not write
  it, and deleting a user's files is not ours to do);
* with ``keep=True`` (a resumable command: ``campaign``) nothing is moved:
  the folder's files stay where they are and are read in place, and the
  manifest keeps listing them (a resume killed at any instant loses no
  finished record: reliability review).

The folder is locked for the command (:mod:`ctilc_runtime.output.folder_lock`:
a second command on the same ``--out`` is refused while the first runs; a
killed run leaves no stale lock) before anything in it is looked at, and
unlocked by :func:`release` after everything else.

While a folder is claimed, :func:`record` (called by
:func:`ctilc_runtime.output.atomic.write_bytes` before the rename) appends
the path of every file written under it, one relative path per line, so
even a run killed half-way leaves a manifest listing what it wrote.
Appends of one short line are atomic on POSIX, so forked workers may
record too.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ilc_analysis.exceptions import InvalidParameter

from ctilc_runtime.output import folder_lock

__all__ = ["MANIFEST_NAME", "PREVIOUS_NAME", "claim", "record", "release", "listed", "writer_of"]

MANIFEST_NAME = ".ctilc-manifest"
#: Where the previous run's files wait until the command has written something.
PREVIOUS_NAME = ".ctilc-previous"
_HEADER = "# files written by ctilc into this folder (one per line); the next ctilc run here deletes them\n"
#: The manifest line naming the subcommand that wrote the folder.
_COMMAND = "# command:"
#: Claimed folder -> (relative paths of the previous run moved aside, folder created by the claim, kept in place,
#: the folder's lock).
_CLAIMED: dict[Path, tuple[list[str], bool, bool, folder_lock.FolderLock]] = {}
_SEEN: set[Path] = set()


def listed(folder: str | os.PathLike[str]) -> list[str]:
    """Relative paths the manifest of ``folder`` lists (empty without one), in order, without duplicates."""
    path = Path(folder) / MANIFEST_NAME
    if not path.is_file():
        return []
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    return list(dict.fromkeys(line for line in lines if line and not line.startswith("#")))


def _move_aside(folder: Path) -> list[str]:
    """Move every listed file into PREVIOUS_NAME; return the relative paths moved."""
    root = folder.resolve()
    previous = root / PREVIOUS_NAME
    if previous.exists():
        shutil.rmtree(previous)                   # left by a killed run: ours, and stale
    moved: list[str] = []
    parents: set[Path] = set()
    for rel in listed(folder):
        target = (root / rel).resolve()
        if root not in target.parents or target.name == MANIFEST_NAME or previous in target.parents:
            continue                              # never outside the folder
        if target.is_file() or target.is_symlink():
            dest = previous / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(target, dest)
            moved.append(rel)
        parents.update(p for p in target.parents if root in p.parents)
    for d in sorted(parents, key=lambda p: len(p.parts), reverse=True):
        try:
            d.rmdir()                             # only when empty
        except OSError:
            pass
    return moved


def _writer(folder: Path) -> str | None:
    """The command named in ``folder``'s manifest (None: none named, a manifest of an earlier version)."""
    try:
        lines = (folder / MANIFEST_NAME).read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return None
    return next((ln[len(_COMMAND):].strip() for ln in lines[:3] if ln.startswith(_COMMAND)), None)


def _check_folder(path: Path, *, flag: str, command: str | None) -> bool:
    """Raise unless ``path`` (a locked folder) may be claimed; True when it has a manifest."""
    if (path / MANIFEST_NAME).is_file():
        other = _writer(path)
        if command is not None and other is not None and other != command:
            raise InvalidParameter(f"{flag}: expected a new folder or one `ctilc {command}` wrote, got "
                                   f"{str(path)!r}, written by `ctilc {other}` (its files would be replaced)")
        return True
    stray = sorted(e.name for e in path.iterdir() if e.name != folder_lock.LOCK_NAME)
    if stray:
        raise InvalidParameter(f"{flag}: expected an empty folder or one ctilc wrote (with {MANIFEST_NAME}), "
                               f"got {str(path)!r} holding {stray[0]!r} and {len(stray) - 1} other entries")
    return False


def claim(folder: str | os.PathLike[str], *, flag: str = "--out", command: str | None = None,
          keep: bool = False) -> Path:
    """Take ``folder`` for this command: create and lock it, then clear what ctilc wrote there before.

    ``command`` (the subcommand) is recorded in the manifest; a folder another subcommand wrote is
    refused rather than cleared (``dob --out`` into a ``run`` folder deleted its trials: review finding).
    ``keep`` leaves the previous files in place (a resumable command reads them there).

    Raises
    ------
    InvalidParameter
        ``folder`` is a file, a non-empty folder without a manifest, one another subcommand wrote, or one
        another ctilc process is writing (locked).
    """
    path = Path(folder)
    if str(folder).strip() == "":
        raise InvalidParameter(f"{flag}: expected a folder path, got the empty string {str(folder)!r}")
    if (path.exists() or path.is_symlink()) and not path.is_dir():
        raise InvalidParameter(f"{flag}: expected a usable path (a folder), got the existing file {str(path)!r}")
    created = not path.exists()
    path.mkdir(parents=True, exist_ok=True)
    lock = None
    try:
        lock = folder_lock.acquire(path, flag=flag, command=command)
        has_manifest = _check_folder(path, flag=flag, command=command)
        moved = _move_aside(path) if has_manifest and not keep else []
        if keep and has_manifest:
            if _writer(path) is None and command:        # an earlier version's manifest: name the command now
                _sort_with(path, command)
        else:
            (path / MANIFEST_NAME).write_text(_HEADER + (f"{_COMMAND} {command}\n" if command else ""),
                                              encoding="utf-8")
    except BaseException:
        if lock is not None:
            folder_lock.release(lock)
        if created:
            (path / MANIFEST_NAME).unlink(missing_ok=True)
            try:
                path.rmdir()
            except OSError:
                pass
        raise
    _CLAIMED[path.resolve()] = (moved, created, keep, lock)
    return path


def writer_of(folder: str | os.PathLike[str]) -> str | None:
    """The subcommand a ctilc output folder's manifest names (``"ctilc"`` when it names none; None: no
    manifest, not a ctilc output folder)."""
    path = Path(folder)
    return (_writer(path) or "ctilc") if (path / MANIFEST_NAME).is_file() else None


def record(target: str | os.PathLike[str]) -> None:
    """Append ``target`` to the manifest of the claimed folder holding it (no-op elsewhere)."""
    if not _CLAIMED:
        return
    full = Path(target).resolve()
    if full in _SEEN:
        return
    for root in _CLAIMED:
        if root in full.parents:
            _SEEN.add(full)
            with open(root / MANIFEST_NAME, "a", encoding="utf-8") as fh:
                fh.write(full.relative_to(root).as_posix() + "\n")
            return


def _sort_with(root: Path, writer: str | None) -> None:
    path = root / MANIFEST_NAME
    tmp = path.with_name(MANIFEST_NAME + ".sorting")
    head = _HEADER + (f"{_COMMAND} {writer}\n" if writer else "")
    tmp.write_text(head + "".join(rel + "\n" for rel in sorted(_written(root))), encoding="utf-8")
    os.replace(tmp, path)


def _sort(root: Path) -> None:
    """Rewrite the manifest sorted: parallel writers append in any order, and a tracked manifest (the
    reference report's) must be byte-identical when the same files were written."""
    if (root / MANIFEST_NAME).is_file():
        _sort_with(root, _writer(root))


def _written(root: Path) -> list[str]:
    """Listed files that exist (a command may remove what it wrote when it fails half-way: import-bag)."""
    return [rel for rel in listed(root) if (root / rel).exists() or (root / rel).is_symlink()]


def release() -> None:
    """End the command: drop the previous run's files (or restore them if nothing was written); forget the claims.

    The folder's lock is released last, after every file operation."""
    for root, (moved, created, keep, lock) in _CLAIMED.items():
        try:
            _finish(root, moved, created, keep)
        finally:
            folder_lock.release(lock, remove=(root / folder_lock.LOCK_NAME).exists())
            if created and not any(root.iterdir()):
                try:
                    root.rmdir()
                except OSError:
                    pass
    _CLAIMED.clear()
    _SEEN.clear()


def _finish(root: Path, moved: list[str], created: bool, keep: bool) -> None:
    previous = root / PREVIOUS_NAME
    if created and not _written(root):            # nothing written into a folder we created: remove it again
        (root / MANIFEST_NAME).unlink(missing_ok=True)
        return
    if keep:                                      # resumable: never delete what the folder held
        _sort(root)
        return
    if not _written(root) and moved:              # nothing written (refused input): put the old run back
        for rel in moved:
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            os.replace(previous / rel, root / rel)
        with open(root / MANIFEST_NAME, "a", encoding="utf-8") as fh:
            fh.write("".join(rel + "\n" for rel in moved))
    if previous.exists():
        shutil.rmtree(previous)
    _sort(root)
