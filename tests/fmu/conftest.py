"""Build the mock FMU of tests/fmu/mock with gcc, once per test session."""

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

MOCK = Path(__file__).parent / "mock"


def build_mock(out_dir: Path, version: int) -> Path:
    ident = f"mock{version}"
    lib = out_dir / f"{ident}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", "-o", str(lib), str(MOCK / f"{ident}.c")],
                   check=True, capture_output=True)
    fmu = out_dir / f"Mock{version}.fmu"
    folder = "linux64" if version == 2 else "x86_64-linux"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(MOCK / f"modelDescription{version}.xml", "modelDescription.xml")
        z.write(lib, f"binaries/{folder}/{ident}.so")
    return fmu


@pytest.fixture(scope="session")
def mock_fmus(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.fail("gcc is needed to build the mock FMUs")
    out = tmp_path_factory.mktemp("mock_fmus")
    return {version: build_mock(out, version) for version in (2, 3)
            if (MOCK / f"mock{version}.c").exists()}
