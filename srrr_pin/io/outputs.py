"""Output folders written whole or not at all.

A command writes its result into a temporary folder beside the target and renames it into
place at the end, so the target holds the old complete result or the new complete one,
never a mix (an interrupt leaves the old one; a crash between the two renames leaves the
old one under ``.NAME.old-PID`` beside it).  The target is checked before any work: it must
be a folder (or not exist yet) in a writable folder, and hold nothing but a former result of
the same command, since the whole folder is replaced.  Every result folder holds a small
manifest (:data:`MANIFEST`), by which srrr-pin knows its own folders again: an existing folder
without one is refused unless the user says ``--force``.  No output is, or lies inside, an input
(:func:`check_not_an_input`), and no output folder holds an input.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import SrrrPinError

#: The file srrr-pin writes into every result folder (:func:`atomic_folder`): its name and the files written.
MANIFEST = ".srrr-pin-result.json"


def _real(path) -> Path:
    return Path(os.path.realpath(path))  # symlinks resolved, also for a path that does not exist yet


def check_not_an_input(out, inputs, flag: str = "--out", folder: bool = False) -> None:
    """Raise if the output ``out`` is, or lies inside, one of ``inputs``, or (a folder) holds one.

    Parameters
    ----------
    out : str or Path
        The output file or folder.
    inputs : iterable of (str, str or Path)
        ``(option, path)`` of every file and folder the command reads; ``None`` paths are skipped.
    flag : str
        How the user named the output, for the message.
    folder : bool
        ``out`` is a folder, replaced whole: an input inside it would be lost too.

    Raises
    ------
    SrrrPinError
        Naming both paths (symlinks resolved).

    Examples
    --------
    >>> check_not_an_input("out/model.json", [("--model", "model.json")])
    >>> check_not_an_input("model.json", [("--model", "model.json")])
    Traceback (most recent call last):
    ...
    srrr_pin.errors.SrrrPinError: --out model.json: is the input --model model.json; give another output
    """
    target = _real(out)
    for option, path in inputs:
        if path is None:
            continue
        source = _real(path)
        if target == source:
            why = "is the input"
        elif source in target.parents:
            why = "lies inside the input"
        elif folder and target in source.parents:
            why = "would replace a folder that holds the input"
        else:
            continue
        raise SrrrPinError(f"{flag} {out}: {why} {option} {path}; give another output")


def check_output_folder(path, outputs, flag: str = "--out", force: bool = False, inputs=()) -> Path:
    """Raise a clear error now, before the work, if ``path`` cannot take a result.

    Parameters
    ----------
    path : str or Path
    outputs : sequence of str
        File names (glob patterns) the command writes there.
    flag : str
        How the user named the folder, for the message.
    force : bool
        Replace an existing folder that srrr-pin did not write (no :data:`MANIFEST`), or one holding
        files the command does not write.  Never an input, nor the folder one works in.
    inputs : iterable of (str, str or Path)
        ``(option, path)`` of what the command reads (:func:`check_not_an_input`).
    """
    path = Path(path)
    check_not_an_input(path, inputs, flag, folder=True)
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
        names = sorted(os.listdir(path))
        if _real(path) in (_real(Path.cwd()), *_real(Path.cwd()).parents):
            raise SrrrPinError(f"{flag} {path}: is the folder you work in or holds it; the whole folder is "
                               "replaced by the result, so give a new folder")
        if names and MANIFEST not in names and not force:
            raise SrrrPinError(f"{flag} {path}: is a folder srrr-pin did not write (it has no {MANIFEST}) and "
                               "the whole folder is replaced by the result: give a new folder, or --force to "
                               "replace it")
        foreign = [n for n in names if n != MANIFEST and not any(fnmatch.fnmatch(n, p) for p in outputs)]
        if foreign and not force:
            raise SrrrPinError(f"{flag} {path}: holds files this command did not write ({', '.join(foreign[:5])}"
                               f"{', ...' if len(foreign) > 5 else ''}); the whole folder is replaced by the "
                               "result, so give a new folder or a former result's, or --force to replace it")
    return path


def check_output_file(path, flag: str = "--out", inputs=()) -> Path:
    """Raise a clear error now, before the work, if the file ``path`` cannot be written.

    Parameters
    ----------
    path : str or Path
    flag : str
        How the user named the file, for the message.
    inputs : iterable of (str, str or Path)
        ``(option, path)`` of what the command reads (:func:`check_not_an_input`).

    Raises
    ------
    SrrrPinError
        ``path`` is an input or lies inside one, is a folder, or the folder it goes in does not exist or
        cannot be written (permissions, a read-only or pseudo file system such as /proc).
    """
    path = Path(path)
    check_not_an_input(path, inputs, flag)
    if path.is_dir():
        raise SrrrPinError(f"{flag} {path}: is a folder; give a file name")
    parent = path.absolute().parent
    if not parent.is_dir():
        raise SrrrPinError(f"{flag} {path}: folder {parent} does not exist")
    try:  # the probe of check_output_folder: /proc and read-only file systems answer here, not at the end
        os.remove(tempfile.mkstemp(prefix=f".{path.name}.probe.", dir=parent)[1])
    except OSError as exc:
        raise SrrrPinError(f"{flag} {path}: cannot write in {parent} ({exc.strerror})") from None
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
        written = sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*") if p.is_file())
        (tmp / MANIFEST).write_text(json.dumps({"written_by": "srrr-pin", "files": written}, indent=1) + "\n")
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
