"""Output folders written whole or not at all.

A command writes its result into a temporary folder beside the target and renames it into
place at the end, so the target holds the old complete result or the new complete one,
never a mix (an interrupt leaves the old one; a crash between the two renames leaves the
old one under ``.NAME.old-PID`` beside it).  The target is checked before any work: it must
be a folder (or not exist yet) in a writable folder, and hold nothing but a former result of
the same command, since the whole folder is replaced.
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import SrrrPinError


def check_output_folder(path, outputs, flag: str = "--out") -> Path:
    """Raise a clear error now, before the work, if ``path`` cannot take a result.

    Parameters
    ----------
    path : str or Path
    outputs : sequence of str
        File names (glob patterns) the command writes there.
    flag : str
        How the user named the folder, for the message.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise SrrrPinError(f"{flag} {path}: exists and is not a folder")
    ancestor = path.absolute().parent
    while not ancestor.exists():  # missing folders above are made at the end, as mkdir -p would
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise SrrrPinError(f"{flag} {path}: {ancestor} is not a folder")
    try:  # a real probe: permissions, read-only and pseudo file systems (/proc) all answer here
        os.rmdir(tempfile.mkdtemp(prefix=".srrr-pin-probe.", dir=ancestor))
    except OSError as exc:
        raise SrrrPinError(f"{flag} {path}: cannot write in {ancestor} ({exc.strerror})") from None
    if path.is_dir():
        foreign = sorted(n for n in os.listdir(path) if not any(fnmatch.fnmatch(n, p) for p in outputs))
        if foreign:
            raise SrrrPinError(f"{flag} {path}: holds files this command did not write ({', '.join(foreign[:5])}"
                               f"{', ...' if len(foreign) > 5 else ''}); the whole folder is replaced by the "
                               "result, so give a new folder or a former result's")
    return path


def check_output_file(path, flag: str = "--out") -> Path:
    """Raise a clear error now, before the work, if the file ``path`` cannot be written.

    Parameters
    ----------
    path : str or Path
    flag : str
        How the user named the file, for the message.

    Raises
    ------
    SrrrPinError
        ``path`` is a folder, or the folder it goes in does not exist.
    """
    path = Path(path)
    if path.is_dir():
        raise SrrrPinError(f"{flag} {path}: is a folder; give a file name")
    if not path.absolute().parent.is_dir():
        raise SrrrPinError(f"{flag} {path}: folder {path.absolute().parent} does not exist")
    return path


@contextlib.contextmanager
def atomic_folder(path):
    """Yield a temporary folder beside ``path``; on success it replaces ``path``, on any failure it goes."""
    path = Path(path)
    parent = path.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent))
    try:
        yield tmp
        if path.exists():
            old = parent / f".{path.name}.old-{os.getpid()}"
            os.rename(path, old)
            os.rename(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_file(path):
    """Write a file whole or not at all: yields a temporary path beside ``path``, renamed onto it on success.

    The file gets the permissions a plain ``open(path, "w")`` would give (0666 less the umask),
    not the owner-only ones of a temporary file.  On an exception the temporary file is removed
    and ``path`` keeps what it held.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.absolute().parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
