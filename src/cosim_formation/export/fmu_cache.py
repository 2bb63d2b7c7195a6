"""A folder of FMUs kept by the content they were built from.

:class:`FmuCache` names each FMU ``<stem>-<key>.fmu``, the key a digest of everything the
build reads (the caller's parts and the exporter's sources), and builds it only when that
file is not there yet: in the user's cache folder
(:func:`cosim_formation.cachedir.cache_dir`), else in a scratch folder for the life of the
object. A build goes to a temporary folder beside the file and is moved into place whole,
so a failed build leaves nothing and two processes building the same FMU both end with it.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

#: the exporter's folder: its C files and modules are part of every key
EXPORT_DIR = Path(__file__).parent
#: the folders a build reads: the exporter's, its C shells, and the one toolchain (its
#: flags and the block-core ABI)
SOURCE_DIRS = (EXPORT_DIR, EXPORT_DIR / "c", EXPORT_DIR.parent / "native")


def sources_digest() -> str:
    """A digest of the C, header and Python files of :data:`SOURCE_DIRS` (not recursive)."""
    digest = hashlib.sha256()
    for folder in SOURCE_DIRS:
        for path in sorted(folder.iterdir()):
            if path.is_file() and path.suffix in (".c", ".h", ".py"):
                digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


class FmuCache:
    """Content-addressed FMUs in one folder (see the module docstring).

    Parameters
    ----------
    kind : str
        The subfolder of the user's cache folder (``ssp-fmus``, ``modelica-fmus``).
    folder : Path or None
        Keep the FMUs here instead (the cache folder's ``kind`` by default, or a scratch
        folder when the cache is off).

    """

    def __init__(self, kind: str, folder: Path | None = None) -> None:
        if folder is None:
            from cosim_formation.cachedir import cache_dir

            base = cache_dir()
            folder = None if base is None else base / kind
        self._scratch = tempfile.TemporaryDirectory(prefix=f"{kind}-")
        self.folder = Path(self._scratch.name) if folder is None else folder

    def get(self, stem: str, parts: Iterable[bytes], build: Callable[[Path], Path]) -> Path:
        """The FMU of ``parts``, built by ``build(target)`` when it is not kept yet.

        Parameters
        ----------
        stem : str
            The start of its file name (a model identifier).
        parts : iterable of bytes
            Everything the build depends on.
        build : callable
            ``build(target) -> target``: writes the FMU (raises ExportError on failure).

        """
        key = hashlib.sha256()
        for part in parts:
            key.update(hashlib.sha256(part).digest())
        target = self.folder / f"{stem}-{key.hexdigest()[:20]}.fmu"
        if not target.is_file():
            self.folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=self.folder, prefix=".build-") as tmp:
                built = build(Path(tmp) / f"{stem}.fmu")
                shutil.move(str(built), str(target))
        return target

    def close(self) -> None:
        """Remove the scratch folder (FMUs in the user's cache folder stay)."""
        self._scratch.cleanup()
