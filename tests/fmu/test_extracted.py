"""FMU archives are extracted once per process, unless the FMU forbids sharing."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

from cosim_formation.fmu import FMUBlock
from cosim_formation.master import Diagram, simulate


def _once_per_process(fmu: Path, out: Path) -> Path:
    """A copy of ``fmu`` whose description says canBeInstantiatedOnlyOncePerProcess."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"<CoSimulation ",
                                    b'<CoSimulation canBeInstantiatedOnlyOncePerProcess="true" ')
            dst.writestr(item, data)
    return out


def test_blocks_of_one_fmu_share_one_folder_that_outlives_them(mock_fmus) -> None:
    a, b = (FMUBlock(n, mock_fmus[2], inputs=[], start={"x0": 1.0}) for n in "ab")
    assert a._unzip == b._unzip
    folder = Path(a._unzip)
    result = simulate(Diagram().add(a, b), step=0.1, stop_time=0.5)  # u keeps its start 0
    assert (result["a.x"] == 1.0).all() and (result["b.x"] == 1.0).all()
    a.close()
    b.close()
    assert folder.is_dir()  # kept for the next run of this process
    c = FMUBlock("c", mock_fmus[2])
    assert Path(c._unzip) == folder
    c.close()


def test_a_changed_file_is_extracted_again(mock_fmus, tmp_path) -> None:
    copy = tmp_path / "Mock.fmu"
    copy.write_bytes(mock_fmus[2].read_bytes())
    first = FMUBlock("a", copy)._unzip
    os.utime(copy, ns=(1, 1))  # same content, another modification time
    assert FMUBlock("b", copy)._unzip != first


def test_an_fmu_instantiable_once_gets_a_private_folder(mock_fmus, tmp_path) -> None:
    fmu = _once_per_process(mock_fmus[2], tmp_path / "Once.fmu")
    a, b = FMUBlock("a", fmu), FMUBlock("b", fmu)
    assert a._unzip != b._unzip
    folder = Path(a._unzip)
    a.close()
    assert not folder.exists()
    b.close()
