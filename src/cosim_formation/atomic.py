"""Files and folders written whole or not at all.

A file is written to a temporary name in its target's folder and moved into place with
:func:`os.replace` only once it is complete, so a reader never sees half of it and a
failure leaves the previous file (if any) as it was. The file gets the permissions a
plain ``open(path, "w")`` would give (0666 less the umask), not the 0600 of a temporary
file.

A results folder is written whole (:func:`staged_folder`): every file goes into a staging
folder ``.NAME.stage-PID-XXXX`` beside it, which is then exchanged with the old folder in
one ``renameat2(RENAME_EXCHANGE)`` call (Linux 3.15+, on file systems that support it), so
a reader sees the old folder or the new one, never a mix. Where the kernel or the file
system refuses the exchange, the old folder is first renamed aside and the new one renamed
into place: between these two renames the folder is missing (never mixed). While a folder
is written, ``.NAME.lock`` beside it is locked (``flock``; the kernel releases it when the
process dies, also on SIGKILL): a second writer is refused, and the next writer removes the
staging folders a killed run left behind.

:func:`check_output` checks an output location before any work starts.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from cosim_formation.errors import OutputError

#: the file that marks a folder as written by this package (a folder without it that is
#: not empty is never replaced)
MARKER = ".cosim-formation"
#: a non-empty folder holding one of these is a results folder of this package (the files
#: of the versions before the marker)
OURS = (MARKER, "summary.json", "analysis.json")
#: renameat2 flag: exchange the two paths atomically
RENAME_EXCHANGE = 2
_AT_FDCWD = -100
#: the lock files this process holds (a nested writer of the same output does not lock again)
_HELD: set[Path] = set()


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it to ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or PathLike
        The file to write; its folder is created if missing.

    Yields
    ------
    Path
        Where to write the content. It is removed if the block raises.

    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part",
                                    dir=target.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, target)
    finally:
        temporary.unlink(missing_ok=True)


@contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any
                ) -> Iterator[IO]:
    """Open a file for writing that appears at ``path`` only when closed without error.

    Parameters
    ----------
    path : str or PathLike
        The file to write.
    mode : str
        ``"w"`` (text) or ``"wb"`` (bytes).
    **kwargs
        Passed to :func:`open` (``encoding``, ``newline``).

    """
    with atomic_path(path) as temporary, open(temporary, mode, **kwargs) as stream:
        yield stream


def write_text_atomically(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all; return the path."""
    with atomic_open(path, "w", encoding="utf-8") as stream:
        stream.write(text)
    return Path(path)


# --- output locations -----------------------------------------------------------------------
def identity(command: str, of: Path | str, options: Mapping[str, Any] | None = None
             ) -> dict[str, Any]:
    """What a command writes into its output's :data:`MARKER`: itself, what it ran, how.

    Parameters
    ----------
    command : str
        The command (``run``, ``sweep``, ...).
    of : Path or str
        The file it ran (made absolute, not resolved: the path as the user named it), or a
        phrase for what it ran when there is no file.
    options : mapping, optional
        Option -> value of the options that change what it writes; those that are None
        or ``[]`` are left out.

    """
    what = os.path.abspath(of) if isinstance(of, Path) else of
    given = {k: v for k, v in dict(options or {}).items() if v not in (None, [])}
    return {"command": command, "of": what, "options": given}


def read_identity(folder: str | os.PathLike[str]) -> dict[str, Any] | None:
    """What a results folder says it holds (its :data:`MARKER`), or None when it says nothing.

    The marker holds JSON ``{"written_by": "cosim-formation", "identity": {...}}``: the
    command, what it ran (``of``) and its options (``options``). Folders written before
    the marker had one, and foreign text, say nothing.
    """
    try:
        data = json.loads((Path(folder) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeError):
        return None
    identity = data.get("identity") if isinstance(data, dict) else None
    return identity if isinstance(identity, dict) else None


def describe(identity: Mapping[str, Any]) -> str:
    """``run paper-table1.toml --stop-time 40``: an identity in the words of a command line."""
    words = [str(identity.get("command", "?")), str(identity.get("of", ""))]
    for option, value in dict(identity.get("options") or {}).items():
        values = value if isinstance(value, list) else [value]
        words += [f"{option} {v}" if v is not True else option for v in values]
    return " ".join(w for w in words if w)


def check_output(path: str | os.PathLike[str], *, folder: bool, replace: bool = True,
                 identity: Mapping[str, Any] | None = None, force: bool = False) -> Path:
    """Check that ``path`` can be written, before any work starts.

    Parameters
    ----------
    path : str or PathLike
        The output folder (``folder`` True) or file.
    folder : bool
        Whether ``path`` is a folder.
    replace : bool
        The folder is replaced whole (:func:`staged_folder`): a folder holding files this
        package did not write is refused. False for a folder written into (a campaign's).
    identity : mapping, optional
        What this command writes there (:func:`describe`); a folder whose marker names
        something else (another scenario, other options) is refused unless ``force``.
        The same command run again replaces its own results.
    force : bool
        Replace a results folder of this package whatever it holds.

    Returns
    -------
    Path
        ``path``, absolute.

    Raises
    ------
    OutputError
        ``path`` is of the wrong kind, a parent is a file, it cannot be written there
        ("cannot write PATH: reason"), a folder to replace holds files this package did
        not write, or another command's results (naming them and the way out).

    """
    target = Path(os.path.abspath(path))
    if target.exists() or target.is_symlink():
        if folder and not target.is_dir():
            raise OutputError(f"{path}: is a file, not a folder (give a folder to write)")
        if not folder and target.is_dir():
            raise OutputError(f"{path}: is a folder (give a file name to write)")
        if folder and replace and any(target.iterdir()) and not any(
                (target / name).exists() for name in OURS):
            raise OutputError(
                f"{path}: the folder holds files this command did not write (no {MARKER}); "
                "it is replaced whole, so give a new or empty folder")
        held = read_identity(target) if folder else None
        if identity is not None and held is not None and dict(held) != dict(identity) \
                and not force:
            raise OutputError(
                f"{path}: holds the results of '{describe(held)}', not of "
                f"'{describe(identity)}'; give --force to replace them, or another --out")
    parent = target.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"cannot write {path}: {parent} is a file, not a folder")
    _writable(parent, path)
    return target


def _writable(folder: Path, path: object) -> None:
    """Refuse a folder that cannot be written: try it (a probe folder, removed at once)."""
    try:
        readonly = bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except OSError:
        readonly = False
    if readonly:
        raise OutputError(f"cannot write {path}: {folder} is on a read-only file system")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {path}: no permission to write in {folder}")
    try:
        probe = tempfile.mkdtemp(prefix=".cosim-formation-probe-", dir=folder)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc} (in {folder})") \
            from None
    with contextlib.suppress(OSError):
        os.rmdir(probe)


def _same_content(a: Path, b: Path) -> bool:
    """The same bytes, or two zip files with the same members (timestamps aside)."""
    if a.read_bytes() == b.read_bytes():
        return True
    if not (zipfile.is_zipfile(a) and zipfile.is_zipfile(b)):
        return False
    with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
        names = za.namelist()
        return names == zb.namelist() and all(za.read(n) == zb.read(n) for n in names)


def _what_is_in(path: Path) -> str:
    """A few words on what a file holds (the start of its text, or its size)."""
    try:
        with path.open("rb") as handle:
            head = handle.read(4096)
    except OSError:
        return "a file"
    if head.startswith(b"PK"):
        return f"a zip file of {path.stat().st_size} bytes"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        return f"a binary file of {path.stat().st_size} bytes"
    first = next((line.strip() for line in text.splitlines() if line.strip()), "")
    if "[[vehicles]]" in text or first.startswith(("title", "[", "#")):
        return f"a TOML file (a scenario?) starting {first[:50]!r}"
    return f"a text file starting {first[:50]!r}"


@contextmanager
def replacing_file(path: str | os.PathLike[str], *, force: bool = False) -> Iterator[Path]:
    """Yield a temporary path for a new ``path``; move it there when the block succeeds.

    A ``path`` that exists is replaced only when it holds what was written now (the
    same command run again) or with ``force``; otherwise nothing is replaced and
    :class:`OutputError` names what the file holds and the way out.
    """
    target = Path(path)
    with atomic_path(target) as temporary:
        yield temporary
        if target.is_file() and not force and not _same_content(temporary, target):
            raise OutputError(
                f"{path}: already holds {_what_is_in(target)}, not what this command writes "
                "now; give --force to replace it, or another --out")


# --- locks ----------------------------------------------------------------------------------
@contextmanager
def output_lock(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the lock of ``path`` (its lock file ``.NAME.lock`` beside it) for the block.

    Taken again inside the block by the same process, it is not locked twice.

    Raises
    ------
    OutputError
        Another process holds it (its pid, when it wrote one, is named).

    """
    target = Path(os.path.abspath(path))
    lock = target.parent / f".{target.name}.lock"
    if lock in _HELD:
        yield lock
        return
    lock.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            raise OutputError(
                f"{path}: another run is writing it (lock {lock} held"
                f"{f' by pid {holder}' if holder else ''}); wait for it or choose another "
                "output") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        _HELD.add(lock)
        try:
            yield lock
        finally:
            _HELD.discard(lock)
            os.ftruncate(fd, 0)
            lock.unlink(missing_ok=True)  # only while holding it: no one else can be in
    finally:
        os.close(fd)


# --- folders --------------------------------------------------------------------------------
def _renameat2() -> Any | None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        function = libc.renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                         ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


def exchange(new: Path, old: Path) -> bool:
    """Put folder ``new`` at ``old``; afterwards ``new`` holds the old folder, if any.

    Parameters
    ----------
    new, old : Path
        Two paths in the same folder; ``new`` exists.

    Returns
    -------
    bool
        True when the exchange was one atomic call; False when the fallback (rename the
        old folder aside, then the new one into place) or a plain rename was used.

    """
    if not os.path.lexists(old):
        os.rename(new, old)
        return True
    function = _renameat2()
    if function is not None:
        result = function(_AT_FDCWD, os.fsencode(new), _AT_FDCWD, os.fsencode(old),
                          RENAME_EXCHANGE)
        if result == 0:
            return True
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
            raise OSError(code, os.strerror(code), str(old))
    aside = old.parent / f".{old.name}.old-{os.getpid()}"
    os.rename(old, aside)  # from here until the next rename, `old` is missing
    os.rename(new, old)
    os.rename(aside, new)
    return False


@contextmanager
def staged_folder(path: str | os.PathLike[str], *,
                  identity: Mapping[str, Any] | None = None) -> Iterator[Path]:
    """Yield an empty staging folder; when the block succeeds it replaces ``path`` whole.

    The lock of ``path`` is held throughout; stale staging folders of killed runs are
    removed first. When the block raises, the staging folder is removed and ``path`` is
    left as it was.

    Parameters
    ----------
    path : str or PathLike
        The output folder (checked with :func:`check_output`).
    identity : mapping, optional
        What the folder holds, written into its marker (:func:`read_identity`).

    Yields
    ------
    Path
        The staging folder, to fill.

    """
    out = check_output(path, folder=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    with output_lock(out):  # the lock held: the staging folders of killed runs can go
        for pattern in (f".{out.name}.stage-*", f".{out.name}.*.tmp", f".{out.name}.old-*"):
            for stale in out.parent.glob(pattern):
                if stale.is_dir() and not stale.is_symlink():
                    shutil.rmtree(stale, ignore_errors=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.stage-{os.getpid()}-",
                                      dir=out.parent))
        try:
            os.chmod(stage, 0o777 & ~_umask())
            yield stage
            marker = {"written_by": "cosim-formation",
                      **({"identity": dict(identity)} if identity is not None else {})}
            (stage / MARKER).write_text(json.dumps(marker, indent=1) + "\n",
                                        encoding="utf-8")
            exchange(stage, out)
        finally:
            shutil.rmtree(stage, ignore_errors=True)
