"""The README.md of an FMU folder: each FMU, its model, the tools that built it, checksums.

Made from the FMUs themselves, so it is right whichever of them were rebuilt. Three
checksums per FMU: of ``modelDescription.xml``, of the ``sources/`` tree (both identical on
every rebuild of the same model with the same tools) and of the whole ``.fmu`` file (which
also depends on the C compiler that made the binary).
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from cosim_formation.atomic import write_text_atomically

MANIFEST_NAME = "README.md"

_HEADER = """\
# FMUs

Built by `cosim-formation build-fmus` from the Modelica package in `modelica/`; this file
is written by the same command. Each FMU is FMI {fmi_version} with Co-Simulation (an embedded
adaptive Dormand-Prince 5(4) integrator; parameter `tolerance`) and Model Exchange, the
binary for the platform that built it and the C sources for any other platform.

The FMU files themselves are not kept in version control: build them with
`cosim-formation build-fmus{option}`. Rebuilding with the same tools gives the same
`modelDescription.xml` and `sources/` (the checksums below; the tests check them); the
`.fmu` checksum also depends on the C compiler.
"""


@dataclass(frozen=True)
class FMUSummary:
    """What the manifest says of one FMU."""

    file: str
    fmi_version: str
    model_name: str
    description: str
    generation_tool: str
    guid: str
    platforms: tuple[str, ...]
    n_variables: int
    model_description_sha256: str
    sources_sha256: str
    fmu_sha256: str


def sources_digest(archive: zipfile.ZipFile) -> str:
    """SHA-256 over the names and bytes of the ``sources/`` entries, in name order."""
    digest = hashlib.sha256()
    for name in sorted(n for n in archive.namelist() if n.startswith("sources/")):
        digest.update(name.encode() + b"\0" + archive.read(name) + b"\0")
    return digest.hexdigest()


def summarize(path: Path) -> FMUSummary:
    """Read an FMU's summary from its archive."""
    with zipfile.ZipFile(path) as archive:
        xml = archive.read("modelDescription.xml")
        root = ET.fromstring(xml)
        platforms = sorted({n.split("/")[1] for n in archive.namelist()
                            if n.startswith("binaries/") and n.count("/") >= 2})
        sources = sources_digest(archive)
    return FMUSummary(
        file=path.name,
        fmi_version=root.get("fmiVersion", ""),
        model_name=root.get("modelName", ""),
        description=root.get("description", ""),
        generation_tool=root.get("generationTool", ""),
        guid=root.get("guid") or root.get("instantiationToken") or "",
        platforms=tuple(platforms),
        n_variables=len(root.findall("ModelVariables/*")),
        model_description_sha256=hashlib.sha256(xml).hexdigest(),
        sources_sha256=sources,
        fmu_sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
    )


def manifest_text(summaries: list[FMUSummary]) -> str:
    """The README.md text for these FMUs."""
    versions = sorted({s.fmi_version for s in summaries}) or ["2.0"]
    packages = sorted({s.model_name.rsplit(".", 2)[-2] for s in summaries
                       if s.model_name.count(".") >= 2} - {"Plants"})
    option = "" if versions == ["2.0"] else " --fmi-version 3"
    option += "".join(f" --package {p}" for p in packages[:1])
    lines = [_HEADER.format(fmi_version=" or ".join(versions), option=option)]
    for s in summaries:
        lines += [
            f"## {s.file}",
            "",
            f"- model: `{s.model_name}` — {s.description}",
            f"- built by: {s.generation_tool}",
            f"- GUID: `{s.guid}`",
            f"- binaries: {', '.join(s.platforms)}; {s.n_variables} variables",
            f"- sha256 modelDescription.xml: `{s.model_description_sha256}`",
            f"- sha256 sources/: `{s.sources_sha256}`",
            f"- sha256 {s.file}: `{s.fmu_sha256}`",
            "",
        ]
    return "\n".join(lines)


def write_manifest(folder: Path) -> Path:
    """Write ``folder/README.md`` for every ``.fmu`` in ``folder``, atomically."""
    summaries = [summarize(p) for p in sorted(Path(folder).glob("*.fmu"))]
    target = Path(folder) / MANIFEST_NAME
    write_text_atomically(target, manifest_text(summaries))
    return target
