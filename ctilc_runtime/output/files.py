"""Files ctilc reads or replaces: regular files only, bounded before anything is read.

Reading (:func:`read_regular`)
    A path the user names may be a FIFO (``open`` blocks for ever), a device (``/dev/zero`` never
    ends), a symbolic link to either, or a file far larger than anything the command can use.  The
    file is opened without following a final symbolic link and without blocking, checked to be a
    regular file (``fstat``) of at most ``max_bytes``, and only then read (at most ``max_bytes + 1``
    bytes, so a file that grows meanwhile is still bounded).

Writing over a file (:func:`check_output_file`)
    A command that writes one named file (``learn --out NEXT.csv``) may create a new regular file;
    an existing path is replaced only with ``force`` and only when it is a regular file that is not
    one of the command's inputs (compared by device and inode, so a hard link or another spelling of
    the path is caught too).  FIFOs, devices, sockets, directories and symbolic links are refused:
    the atomic rename of :func:`ctilc_runtime.output.atomic.write_bytes` would replace the node itself
    (as root, ``/dev/null``).

Every refusal is an :class:`~ilc_analysis.exceptions.InvalidParameter` whose one-line message names
the argument or key (``what``) and the path.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import Iterable

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["kind_of", "read_regular", "check_regular", "check_output_file", "same_file"]


def kind_of(mode: int) -> str:
    """Human name of a file type (``st_mode``): "a FIFO", "a character device", ..."""
    for test, name in ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a directory"), (stat.S_ISREG, "a regular file")):
        if test(mode):
            return name
    return "a special file"


def check_regular(path: str | os.PathLike[str], *, what: str, max_bytes: int | None = None,
                  follow_links: bool = False) -> os.stat_result:
    """``lstat`` of ``path``: raise unless it is a regular file (no link, FIFO, device) of at most ``max_bytes``.

    ``follow_links``: a symbolic link to a regular file is accepted (model files in a ROS install tree are
    links); its target must still be a regular file.
    """
    p = Path(path)
    try:
        st = os.stat(p) if follow_links else os.lstat(p)
    except FileNotFoundError:
        dangling = " (a link to a missing file)" if os.path.islink(p) else " (missing)"
        raise InvalidParameter(f"{what}: expected an existing regular file, got {str(p)!r}{dangling}") from None
    except OSError as exc:
        raise InvalidParameter(f"{what}: expected a readable regular file, got {str(p)!r} ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        target = f" to {os.readlink(p)!r}" if stat.S_ISLNK(st.st_mode) else ""
        raise InvalidParameter(f"{what}: expected a regular file, got {kind_of(st.st_mode)}{target} {str(p)!r}")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InvalidParameter(f"{what}: expected a file of at most {max_bytes} bytes, got {st.st_size} bytes in "
                               f"{str(p)!r}")
    return st


def read_regular(path: str | os.PathLike[str], *, what: str, max_bytes: int, follow_links: bool = False) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (module docstring); never blocks on a FIFO.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "a.txt")
    ...     _ = open(p, "w").write("hello")
    ...     read_regular(p, what="--x", max_bytes=10)
    b'hello'
    """
    p = Path(path)
    check_regular(p, what=what, max_bytes=max_bytes, follow_links=follow_links)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | (0 if follow_links else getattr(os, "O_NOFOLLOW", 0))
    try:
        fd = os.open(p, flags)
    except OSError as exc:
        if exc.errno == errno.ELOOP:                       # replaced by a link since the lstat
            raise InvalidParameter(f"{what}: expected a regular file, got a symbolic link {str(p)!r}") from None
        raise InvalidParameter(f"{what}: expected a readable regular file, got {str(p)!r} ({exc.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):                   # replaced by a FIFO or device since the lstat
            raise InvalidParameter(f"{what}: expected a regular file, got {kind_of(st.st_mode)} {str(p)!r}")
        chunks, left = [], max_bytes + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > max_bytes:
        raise InvalidParameter(f"{what}: expected a file of at most {max_bytes} bytes, got a larger one {str(p)!r}")
    return data


def same_file(a: os.stat_result, b: os.stat_result) -> bool:
    """Both stat results describe the same file (device and inode)."""
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def check_output_file(path: str | os.PathLike[str], *, what: str, force: bool,
                      inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Raise unless ``path`` may be written: a new file, or (``force``) an existing regular file not in ``inputs``.

    Parameters
    ----------
    path : path-like
        The file the command is about to write (atomically: a temporary file renamed over it).
    what : str
        The argument, for the message (``--out``).
    force : bool, keyword-only
        Replace an existing regular file.
    inputs : iterable of path-like, keyword-only
        Files the command reads; none of them may be replaced, however they are spelled or linked.
    """
    p = Path(path)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InvalidParameter(f"{what}: expected a new or a regular file, got {kind_of(st.st_mode)} {str(p)!r} "
                               f"(it would be replaced by a regular file)")
    if st is None:
        return
    for item in inputs:
        try:
            other = os.stat(item)
        except OSError:
            continue
        if same_file(st, other):
            raise InvalidParameter(f"{what}: expected a file that is not an input of this command, got {str(p)!r}, "
                                   f"which is {str(item)!r}")
    if not force:
        raise InvalidParameter(f"{what}: expected a new file (or --force to replace a regular file), got the "
                               f"existing file {str(p)!r}")
