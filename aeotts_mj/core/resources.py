"""Where the shipped MJCF and terrain files are, in a source checkout and when installed.

An installed wheel carries ``mjcf/``, ``terrain/`` and ``examples/`` (the sweep specs of
``aeotts sweep --example``) inside the package as ``aeotts_mj/data/``; a source checkout
has them at the repository's top level. Also the one atomic file writer every output goes
through (:func:`write_atomic`).
"""

from __future__ import annotations

import errno
import functools
import os
import tempfile
import uuid
from pathlib import Path

__all__ = [
    "data_dir", "mjcf_dir", "terrain_dir", "write_atomic",
]

_PKG = Path(__file__).resolve().parents[1]
"""The package folder ``aeotts_mj/`` (this module is in ``aeotts_mj/core/``)."""


def data_dir(name: str) -> Path:
    """The directory ``mjcf``, ``terrain`` or ``examples`` of this installation.

    Parameters
    ----------
    name : str
        ``mjcf``, ``terrain`` or ``examples``.

    Returns
    -------
    Path
        ``aeotts_mj/data/NAME`` of a wheel, else ``NAME/`` at the top of a source checkout.

    Raises
    ------
    FileNotFoundError
        If neither exists.
    """
    for candidate in (_PKG / "data" / name, _PKG.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"the {name}/ directory of aeotts-mj is missing (looked in {_PKG / 'data'} "
                            f"and {_PKG.parent})")


def mjcf_dir() -> Path:
    """The folder of the shipped MJCF model files (:func:`data_dir` ``("mjcf")``)."""
    return data_dir("mjcf")


def terrain_dir() -> Path:
    """The folder of the shipped runway height fields (:func:`data_dir` ``("terrain")``)."""
    return data_dir("terrain")


# ---------------------------------------------------------------- atomic files
WRITE_CHUNK_BYTES = 1 << 20
"""Bytes per ``os.write`` call of :func:`write_atomic` (1 MiB: a short write is retried)."""


_AT_FDCWD, _AT_SYMLINK_FOLLOW = -100, 0x400
"""linkat(2) constants of Linux (fcntl.h)."""


@functools.lru_cache(maxsize=1)
def _linkat():
    """libc's ``linkat`` (``os.link`` calls ``link(2)``, which cannot give a name to an
    ``O_TMPFILE`` file through ``/proc/self/fd``), or None."""
    try:
        import ctypes
        fn = ctypes.CDLL(None, use_errno=True).linkat
    except (OSError, AttributeError):
        return None
    fn.argtypes = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_int)
    return fn


def _name_anonymous(fd: int, target: str) -> None:
    """Give the ``O_TMPFILE`` file ``fd`` the name ``target``."""
    import ctypes
    fn = _linkat()
    if fn is None or fn(_AT_FDCWD, f"/proc/self/fd/{fd}".encode(), _AT_FDCWD, os.fsencode(target),
                        _AT_SYMLINK_FOLLOW) != 0:
        err = ctypes.get_errno() if fn is not None else errno.ENOSYS
        raise OSError(err, os.strerror(err), target)


def _anonymous_file(folder: Path, mode: int) -> int | None:
    """A file descriptor of an unnamed file in ``folder`` (Linux ``O_TMPFILE``), or None
    where the system or the file system has none."""
    flag = getattr(os, "O_TMPFILE", None)
    if flag is None or not os.path.isdir("/proc/self/fd") or _linkat() is None:
        return None
    try:
        return os.open(folder, flag | os.O_WRONLY, mode)
    except OSError as exc:
        if exc.errno in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOENT):
            return None
        raise


def write_atomic(path: str | os.PathLike, data: str | bytes, *, mode: int | None = None,
                 durable: bool = False) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` all at once or not at all.

    The bytes go to an unnamed file in the same folder (``O_TMPFILE`` on Linux; elsewhere a
    ``.NAME.*.tmp`` file from ``mkstemp``), which is then given a temporary name and renamed
    over ``path`` with ``os.replace``. On any exception (a full disk, an interrupt) the
    temporary file is removed and an existing ``path`` is untouched; a process killed by a
    signal while writing leaves nothing behind on Linux (the file has no name until it is
    complete). No signal handler or other global state is installed.

    Parameters
    ----------
    path : path
        Target file; missing parent folders are created.
    data : str or bytes
    mode : int, optional
        Permission bits of the file; default ``0o666`` less the umask (an ordinary file).
    durable : bool
        ``fsync`` the data before the rename.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = _anonymous_file(path.parent, 0o666 if mode is None else mode)
    tmp: str | None = None
    try:
        if fd is None:
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            if mode is None:
                umask = os.umask(0)  # mkstemp creates 0600; read the umask to give the usual mode
                os.umask(umask)
                os.fchmod(fd, 0o666 & ~umask)
        if mode is not None:
            os.fchmod(fd, mode)
        view = memoryview(payload)
        while view:
            view = view[os.write(fd, view[:WRITE_CHUNK_BYTES]):]
        if durable:
            os.fsync(fd)
        if tmp is None:
            tmp = str(path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")
            _name_anonymous(fd, tmp)
        os.replace(tmp, path)
        tmp = None
    except BaseException:
        if tmp is not None and os.path.lexists(tmp):
            os.unlink(tmp)
        raise
    finally:
        if fd is not None:
            os.close(fd)
    return path
