"""Where fmpy keeps the FMI C headers, and this machine's FMI platform folder name.

Part of ``fmu/`` because it is the package that may import fmpy; the FMU exporter asks
here instead of importing fmpy itself.
"""

from __future__ import annotations

import platform
import struct
import sys
from pathlib import Path

#: The FMI 2.0 headers an FMU's C sources need.
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: The FMI 3.0 headers an FMU's C sources need.
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")


def fmi_header_dir() -> Path:
    """Folder of the FMI 2.0 and 3.0 C headers shipped with fmpy.

    Returns
    -------
    Path
        A folder that holds ``fmi2Functions.h`` and the other standard headers.

    """
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def fmi2_platform() -> str:
    """The FMI 2.0 ``binaries/`` folder name of this machine: ``linux64``, ``darwin64``, ``win64``.

    Raises
    ------
    RuntimeError
        On a platform FMI 2.0 names no folder for.

    """
    bits = 64 if struct.calcsize("P") == 8 else 32
    system = {"linux": "linux", "darwin": "darwin", "win32": "win"}.get(sys.platform)
    if system is None:
        raise RuntimeError(f"FMI 2.0 has no binaries folder for platform {sys.platform}")
    return f"{system}{bits}"


def fmi3_platform() -> str:
    """The FMI 3.0 ``binaries/`` folder name of this machine, e.g. ``x86_64-linux``."""
    import fmpy

    return fmpy.platform_tuple


def shared_library_suffix() -> str:
    """``.so``, ``.dylib`` or ``.dll``."""
    return {"Darwin": ".dylib", "Windows": ".dll"}.get(platform.system(), ".so")
