"""One command at a time per output folder: a POSIX record lock on ``DIR/.ctilc-lock``.

Two ``ctilc campaign --out D`` at once appended the same points twice (30 rows for 20 points, reliability review);
any two commands writing one folder interleave their files.  :func:`acquire` takes an exclusive,
non-blocking ``fcntl.lockf`` lock on the folder's lock file and refuses the folder when another process
holds it, naming that process.

Why ``lockf`` (POSIX record locks): the kernel drops the lock when the holding process exits, however it
ends (SIGKILL, a crash), so a killed run never leaves a stale lock; and unlike ``flock`` locks they are
not inherited by forked children, so worker processes that outlive a killed parent do not keep the
folder locked.  The lock file is removed on :func:`release`; an acquirer that locked a file which was
removed meanwhile (its inode no longer at the path) retries on the new one.
"""

from __future__ import annotations

import errno
import fcntl
import os
from dataclasses import dataclass
from pathlib import Path

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["LOCK_NAME", "FolderLock", "acquire", "release"]

LOCK_NAME = ".ctilc-lock"
_ATTEMPTS = 10


@dataclass(frozen=True)
class FolderLock:
    """A held lock: the folder, the lock file and its open descriptor."""

    folder: Path
    path: Path
    fd: int


def _holder(fd: int) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        text = os.read(fd, 200).decode("utf-8", "replace").strip()
    except OSError:
        text = ""
    return text or "another process"


def acquire(folder: str | os.PathLike[str], *, flag: str = "--out", command: str | None = None) -> FolderLock:
    """Lock ``folder`` (which must exist) for this process.

    Raises
    ------
    InvalidParameter
        Another process holds the lock (its pid and command are named), or the lock file is a link.
    """
    root = Path(folder)
    path = root / LOCK_NAME
    for _ in range(_ATTEMPTS):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0),
                         0o644)
        except OSError as exc:
            detail = "a symbolic link" if exc.errno == errno.ELOOP else exc.strerror
            raise InvalidParameter(f"{flag}: expected a folder ctilc can lock, got {str(root)!r} ({LOCK_NAME}: "
                                   f"{detail})") from None
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = _holder(fd)
            os.close(fd)
            if exc.errno in (errno.EACCES, errno.EAGAIN):
                raise InvalidParameter(f"{flag}: expected a folder no other ctilc command is writing, got "
                                       f"{str(root)!r}, locked by {holder}") from None
            raise InvalidParameter(f"{flag}: expected a folder ctilc can lock, got {str(root)!r} "
                                   f"({exc.strerror})") from None
        try:
            current = os.stat(path, follow_symlinks=False)
        except FileNotFoundError:
            current = None
        mine = os.fstat(fd)
        if current is not None and (current.st_dev, current.st_ino) == (mine.st_dev, mine.st_ino):
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} (`ctilc {command or '?'}`)\n".encode(), 0)
            return FolderLock(root, path, fd)
        os.close(fd)                          # locked a file its holder removed meanwhile: take the new one
    raise InvalidParameter(f"{flag}: expected a folder ctilc can lock, got {str(root)!r} (its lock file kept "
                           f"changing)")


def release(lock: FolderLock, *, remove: bool = True) -> None:
    """Remove the lock file (``remove``) and drop the lock (closing the descriptor releases it)."""
    if remove:
        try:
            lock.path.unlink()
        except OSError:
            pass
    try:
        os.close(lock.fd)
    except OSError:
        pass
