"""One C toolchain: the compiler, its flags, the cache of built libraries, failures.

Every piece of C the package compiles goes through here: the FMUs' binaries at export
(:func:`compile_shared`), the libraries loaded into this process at run time, the
compiled step loop with its block cores, the 17-digit CSV formatter (:func:`library`),
and the programs and libraries it builds for others to load or run, the host process of
an isolated FMU and its proxy FMU's binary (:func:`built`).

- **Compiler**: ``$CC``, else ``gcc``, else ``cc`` (:func:`compiler`).
- **Flags** (:data:`FLAGS`): C99, ``-O2``, position independent, and
  ``-ffp-contract=off``: no fused multiply-add (GCC fuses outside ISO mode on processors
  with FMA, clang within expressions), so that a C form gives the same bits as the Python
  it reproduces on every machine. A use adds its own (an FMU hides its symbols).
- **Cache**: a run-time library is built once into ``<cache folder>/native/`` (see
  :mod:`cosim_formation.cachedir`; a temporary folder when the cache is off) under the
  SHA-256 of its sources' names and texts, the flags, the compiler and the platform, so a
  changed source is built again; processes that race for it each write whole and rename.
  Every translation unit's object is kept too, in ``native/objects/``, under the digest
  of its preprocessed text (:func:`compile_shared`).
- **Failure**: :class:`~cosim_formation.errors.CompileError`, naming what was built, the
  command's exit status and the compiler's messages. A caller that has a plain path for
  the case catches it and says that it fell back, and why.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

from cosim_formation.cachedir import cache_dir
from cosim_formation.errors import CompileError

#: the flags of every compilation (see the module docstring)
FLAGS = ("-std=c99", "-O2", "-fPIC", "-ffp-contract=off")
#: what an FMU's binary adds: only the FMI functions are visible; warnings shown
FMU_FLAGS = ("-fvisibility=hidden", "-Wall", "-Wno-unused-function", "-Wno-unused-variable")
#: longest a compilation may take, s
TIMEOUT = 300.0
_lock = threading.Lock()
_loaded: dict[str, ctypes.CDLL] = {}
_identities: dict[str, str] = {}
#: guards _identities (apart from _lock, which library() holds while it compiles)
_identity_lock = threading.Lock()


def compiler() -> str:
    """The C compiler: ``$CC`` when set, else ``gcc``, else ``cc``.

    Raises
    ------
    CompileError
        When ``$CC`` is not a command, or none is found.

    """
    chosen = os.environ.get("CC", "").strip()
    if chosen:
        if shutil.which(chosen) is None:
            raise CompileError(f"no C compiler found: CC={chosen} is not a command")
        return chosen
    for candidate in ("gcc", "cc"):
        if shutil.which(candidate):
            return candidate
    raise CompileError("no C compiler found: install gcc or set CC")


def _run(command: list[str], *, what: str) -> None:
    try:
        done = subprocess.run(command, capture_output=True, text=True, check=False,
                              timeout=TIMEOUT)
    except subprocess.TimeoutExpired as exc:
        raise CompileError(f"{what}: the C compiler took more than {TIMEOUT:.0f} s") from exc
    except OSError as exc:
        raise CompileError(f"{what}: the C compiler could not be run: {exc}") from exc
    if done.returncode != 0:
        raise CompileError(f"{what}: the C compiler failed (exit {done.returncode}):\n"
                           f"{done.stderr.strip()}")


def compile_shared(sources: Sequence[Path], output: Path, *, include: Sequence[Path] = (),
                   flags: Sequence[str] = (), libs: Sequence[str] = (), what: str) -> None:
    """Compile C files into the shared library ``output``.

    Each translation unit is compiled on its own, side by side on the machine's
    processors, then linked. Its object is kept in ``<cache folder>/native/objects/``
    under the digest of its preprocessed text, the flags and the compiler, so a unit that
    preprocesses to the same text (the same model's code in another FMU, a core's unit of
    the same configuration) is compiled once.

    Parameters
    ----------
    sources : sequence of Path
        The C files to compile (one translation unit each).
    output : Path
        The library to write (its folder is created).
    include : sequence of Path
        Folders searched for ``#include "..."`` files.
    flags : sequence of str
        Flags added to :data:`FLAGS` (e.g. :data:`FMU_FLAGS`).
    libs : sequence of str
        Libraries to link, e.g. ``("-ldl",)`` (``-lm`` always).
    what : str
        Names what is built in a failure's message.

    Raises
    ------
    CompileError
        No compiler, or it failed (with its messages).

    """
    _compile_and_link(sources, output, include=include, flags=flags, libs=libs, what=what,
                      link=("-shared",))


def _compile_and_link(sources: Sequence[Path], output: Path, *, include: Sequence[Path],
                      flags: Sequence[str], libs: Sequence[str], what: str,
                      link: Sequence[str]) -> None:
    """Compile each unit side by side (or take its kept object), then link with ``link``."""
    from concurrent.futures import ThreadPoolExecutor

    output.parent.mkdir(parents=True, exist_ok=True)
    common = [compiler(), *FLAGS, *flags]
    includes = [arg for folder in include for arg in ("-I", str(folder))]
    folder = cache_dir()
    kept = None if folder is None else folder / "native" / "objects"
    with tempfile.TemporaryDirectory(prefix="cosim-objects-") as tmp:
        objects = [Path(tmp) / f"{i}_{Path(s).stem}.o" for i, s in enumerate(sources)]
        workers = max(1, min(len(sources), os.cpu_count() or 1))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            problems = list(pool.map(
                lambda pair: _object(common, includes, Path(pair[0]), pair[1], kept=kept,
                                     what=what), zip(sources, objects, strict=True)))
        for problem in problems:
            if problem is not None:
                raise problem
        _run([*common, *link, "-o", str(output), *(str(o) for o in objects), *libs, "-lm"],
             what=what)


def _identity(cc: str) -> str:
    """The compiler's path and version (part of an object's key), asked once."""
    with _identity_lock:
        if cc not in _identities:
            try:
                version = subprocess.run([cc, "--version"], capture_output=True, text=True,
                                         check=False, timeout=TIMEOUT).stdout
            except (OSError, subprocess.TimeoutExpired):
                version = ""
            _identities[cc] = f"{shutil.which(cc)}\0{version}"
        return _identities[cc]


def _object(common: list[str], includes: list[str], source: Path, target: Path, *,
            kept: Path | None, what: str) -> CompileError | None:
    """Compile one unit into ``target`` (or copy its kept object); the failure, if any.

    The folder of kept objects only saves work: when it cannot be read or written, or the
    preprocessor fails, the unit is compiled as it would be without it.
    """
    cached = _kept_object(common, includes, source, target, kept=kept, what=what)
    if cached is not None and cached.is_file():
        try:
            shutil.copyfile(cached, target)
            return None
        except OSError:
            pass
    try:
        _run([*common, *includes, "-c", str(source), "-o", str(target)], what=what)
    except CompileError as exc:
        return exc
    if cached is not None:
        partial = cached.with_name(f".{cached.name}.{os.getpid()}.{threading.get_ident()}")
        try:
            cached.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(target, partial)
            os.replace(partial, cached)  # whole, or not at all
        except OSError:
            partial.unlink(missing_ok=True)
    return None


def _kept_object(common: list[str], includes: list[str], source: Path, target: Path, *,
                 kept: Path | None, what: str) -> Path | None:
    """Where the object of ``source`` is kept: by its preprocessed text (None: not kept)."""
    if kept is None:
        return None
    text = target.with_suffix(".i")
    try:
        _run([*common, *includes, "-E", "-P", str(source), "-o", str(text)], what=what)
        key = hashlib.sha256(repr((common, _identity(common[0]))).encode() + b"\0"
                             + text.read_bytes()).hexdigest()[:32]
    except (CompileError, OSError):
        return None
    return kept / f"{key}.o"


def _key(files: Mapping[str, str], units: Sequence[str], flags: Sequence[str]) -> str:
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    digest.update(repr((list(units), list(FLAGS), list(flags), compiler(),
                        platform.machine(), sys.platform)).encode())
    return digest.hexdigest()[:20]


def library(name: str, files: Mapping[str, str], *, units: Sequence[str] | None = None,
            flags: Sequence[str] = ()) -> ctypes.CDLL:
    """A library built from C texts, compiled once (cached) and loaded once per process.

    Parameters
    ----------
    name : str
        The library's name (a file name stem), for the cache and the messages.
    files : mapping of str to str
        File name -> C text: every file the build needs, headers included, written side
        by side.
    units : sequence of str, optional
        The files compiled (default: every ``.c`` file).
    flags : sequence of str
        Flags added to :data:`FLAGS`.

    Returns
    -------
    ctypes.CDLL

    Raises
    ------
    CompileError
        No compiler, a failed compilation, a library that does not load, or Windows
        (where the package builds no run-time library).

    """
    units = sorted(n for n in files if n.endswith(".c")) if units is None else list(units)
    tag = _key(files, units, flags)
    with _lock:
        if tag in _loaded:
            return _loaded[tag]
        target = built(name, files, units=units, flags=flags)
        try:
            lib = ctypes.CDLL(str(target))
        except OSError as exc:
            raise CompileError(f"library {name}: cannot be loaded from {target}: "
                               f"{exc}") from exc
        _loaded[tag] = lib
        return lib


#: the kinds of :func:`built`: a shared library, or a program
KINDS = ("library", "program")
_program_lock = threading.Lock()
#: (kind, name, key, cache folder) -> what :func:`built` built in this process
_built: dict[tuple[str, str, str, str], Path] = {}


def built(name: str, files: Mapping[str, str], *, units: Sequence[str] | None = None,
          flags: Sequence[str] = (), kind: str = "library", libs: Sequence[str] = ()
          ) -> Path:
    """The path of a library or program built from C texts once (cached), not loaded.

    Parameters
    ----------
    name : str
        Its name (a file name stem), for the cache and the messages.
    files : mapping of str to str
        File name -> C text, headers included, written side by side.
    units : sequence of str, optional
        The files compiled (default: every ``.c`` file).
    flags : sequence of str
        Flags added to :data:`FLAGS`.
    kind : {"library", "program"}
        A shared library (``NAME-HASH.so``) or an executable (``NAME-HASH``).
    libs : sequence of str
        Libraries it links (``-ldl``).

    Returns
    -------
    Path
        The file in ``<cache folder>/native/`` (a temporary folder when the cache is off),
        written whole by whichever process built it first.

    Raises
    ------
    CompileError
        No compiler, a failed compilation, a folder that cannot be written, or Windows
        (where the package builds nothing at run time).

    """
    if sys.platform == "win32":
        raise CompileError(f"{name}: run-time C code is not built on Windows")
    if kind not in KINDS:
        raise CompileError(f"{name}: kind {kind!r} is not one of {list(KINDS)}")
    units = sorted(n for n in files if n.endswith(".c")) if units is None else list(units)
    program = kind == "program"
    tag = _key(files, units, [*flags, *libs, kind])
    folder = cache_dir()
    memo = (kind, name, tag, str(folder))
    with _program_lock:
        known = _built.get(memo)
        if known is not None and known.is_file():  # built here already (cache off too)
            return known
        base = Path(tempfile.mkdtemp(prefix="cosim-native-")) if folder is None \
            else folder / "native"
        target = base / (f"{name}-{tag}" if program else f"{name}-{tag}.so")
        try:
            if not target.is_file():
                _build(files, units, target, flags=flags, what=f"{kind} {name}",
                       program=program, libs=libs)
        except OSError as exc:
            raise CompileError(f"{kind} {name}: cannot be built in {base}: {exc}") from exc
        _built[memo] = target
    return target


def _build(files: Mapping[str, str], units: Sequence[str], target: Path, *,
           flags: Sequence[str], what: str, program: bool = False,
           libs: Sequence[str] = ()) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{target.name}.", dir=target.parent) as tmp:
        folder = Path(tmp)
        for file_name, text in files.items():
            (folder / file_name).write_text(text, encoding="utf-8")
        out = folder / target.name
        _compile_and_link([folder / u for u in units], out, include=[folder], flags=flags,
                          libs=libs, what=what, link=() if program else ("-shared",))
        os.replace(out, target)  # whole, or not at all
