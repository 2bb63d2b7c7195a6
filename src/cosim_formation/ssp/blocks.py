"""The block FMUs of a package (channel, sources, mixer, prediction): built once, cached.

:class:`BlockFmus` builds each FMU a package needs with the builder of its kind in
:mod:`cosim_formation.export` and keeps it: in the user's cache folder
(:func:`cosim_formation.cachedir.cache_dir`, ``ssp-fmus/``) under a key of the kind, the
build arguments (what the build fixes: a topology, a layout, a row count) and the
exporter's sources (C files and modules), else in a scratch folder for the life of the
object. The scenario's values are not part of the build: they are the package's
parameter sets.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from cosim_formation.errors import ExportError

C_DIR = Path(__file__).resolve().parents[1] / "export" / "c"


def _builders() -> dict[str, Callable[..., Path]]:
    from cosim_formation.export import source_fmus as src
    from cosim_formation.export.channel_fmu import build_channel_fmu
    from cosim_formation.export.mixer_fmu import build_mixer_fmu
    from cosim_formation.export.prediction_fmu import build_prediction_fmu

    return {
        "channel": lambda target, topology: build_channel_fmu(topology, target),
        "command": lambda target, layout: src.build_command_fmu(layout, target),
        "command_stream": lambda target, layout: src.build_command_stream_fmu(layout, target),
        "formation": lambda target, followers, rows: src.build_formation_fmu(
            followers, rows, target),
        "input_disturbance": lambda target, layout: src.build_input_disturbance_fmu(
            layout, target),
        "output_disturbance": lambda target, layout: src.build_output_disturbance_fmu(
            layout, target),
        "mixer": lambda target: build_mixer_fmu(target),
        "prediction": lambda target, layout: build_prediction_fmu(layout, target),
    }


def _sources_digest() -> str:
    """A digest of the exporter: its C files and its Python modules."""
    digest = hashlib.sha256()
    for path in sorted([*C_DIR.iterdir(), *C_DIR.parent.glob("*.py")]):
        if path.is_file():
            digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()


class BlockFmus:
    """Build and keep the block FMUs of packages; call as ``fmus(kind, **arguments)``.

    Parameters
    ----------
    cache : Path or None
        Folder that keeps the FMUs between runs (default: ``ssp-fmus/`` in the user's
        cache folder, or none when the cache is off).

    """

    def __init__(self, cache: Path | None = None) -> None:
        if cache is None:
            from cosim_formation.cachedir import cache_dir

            base = cache_dir()
            cache = None if base is None else base / "ssp-fmus"
        self._scratch = tempfile.TemporaryDirectory(prefix="ssp-blocks-")
        self.folder = Path(self._scratch.name) if cache is None else cache
        self._builders = _builders()
        self._digest = _sources_digest()

    def __call__(self, kind: str, **arguments: Any) -> Path:
        """The FMU of ``kind`` built with ``arguments``.

        Raises
        ------
        ExportError
            An unknown kind, or a build that fails.

        """
        if kind not in self._builders:
            raise ExportError(f"no builder of {kind!r} FMUs (known: {sorted(self._builders)})")
        key = hashlib.sha256(repr((kind, sorted(arguments.items()), self._digest)).encode())
        target = self.folder / f"{kind}-{key.hexdigest()[:20]}.fmu"
        if not target.is_file():
            self.folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=self.folder, prefix=".build-") as tmp:
                built = self._builders[kind](Path(tmp) / "block.fmu", **arguments)
                shutil.move(str(built), str(target))
        return target

    def close(self) -> None:
        """Remove the scratch folder (the cached FMUs stay)."""
        self._scratch.cleanup()
