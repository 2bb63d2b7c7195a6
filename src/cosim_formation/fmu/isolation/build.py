"""The host program and the proxy libraries of isolated FMUs, built by the one toolchain.

Both are compiled once from the C files of this folder (``host.c``; ``proxy2.c`` /
``proxy3.c`` with ``proxy.h``; ``channel.h`` for both) into the cache folder, named by the
hash of their texts (:func:`cosim_formation.native.toolchain.built`), and never loaded
into this process: the proxy is loaded by fmpy as an FMU's binary, the host runs as a
process of its own.
"""

from __future__ import annotations

from pathlib import Path

from fmpy.model_description import ModelDescription

from cosim_formation.errors import CompileError
from cosim_formation.native.toolchain import FMU_FLAGS, built

HERE = Path(__file__).parent
#: the proxy's C files of each FMI version
PROXY_SOURCES = {2: ("channel.h", "proxy.h", "proxy2.c"), 3: ("channel.h", "proxy.h", "proxy3.c")}
#: the host's C files
HOST_SOURCES = ("channel.h", "host.c")


def _texts(names: tuple[str, ...]) -> dict[str, str]:
    return {name: (HERE / name).read_text(encoding="utf-8") for name in names}


def host_program() -> Path:
    """The host program (built on first use).

    Raises
    ------
    CompileError
        No compiler, a failed build, or Windows.

    """
    return built("cosim-fmu-host", _texts(HOST_SOURCES), kind="program", libs=("-ldl",))


def proxy_library(version: int) -> Path:
    """The proxy FMU binary of FMI ``version`` (2 or 3), built on first use.

    Only the FMI functions and the ``cosim_proxy_*`` functions are visible.

    Raises
    ------
    CompileError
        No compiler, a failed build, or Windows.

    """
    if version not in PROXY_SOURCES:
        raise CompileError(f"no proxy for FMI version {version}")
    return built(f"cosim-fmu-proxy{version}", _texts(PROXY_SOURCES[version]),
                 flags=FMU_FLAGS, libs=("-ldl",))


def prepare(md: ModelDescription) -> None:
    """Build what isolating the FMU of ``md`` needs (CompileError when it cannot be)."""
    host_program()
    proxy_library(3 if md.fmiVersion.startswith("3") else 2)
