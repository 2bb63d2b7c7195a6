"""Build the test FMUs (tests/fmu/mock, tests/fmu/models) with gcc, once per test session."""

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


@pytest.fixture(scope="session")
def c_fmus(tmp_path_factory):
    """The hand-written C test FMUs by name, each C file compiled once per test session."""
    from c_fmus import build

    if shutil.which("gcc") is None or shutil.which("nm") is None:
        pytest.fail("gcc and nm are needed to build the test FMUs")
    out = tmp_path_factory.mktemp("c_fmus")
    libs: dict = {}
    short = {"EXPERIMENT": 'startTime="0" stopTime="1" stepSize="0.1"', "DT": "1e-3",
             "STOP": "1e300"}
    return {
        "Types2": build(out, "Types2", source="types2", version=2, replace=short, libs=libs),
        "Types3": build(out, "Types3", source="types3", version=3, libs=libs),
        # a default experiment of 1e8 s, no step size, a fine internal step
        "Long2": build(out, "Long2", source="types2", version=2, libs=libs,
                       replace={"EXPERIMENT": 'startTime="0" stopTime="1e8"', "DT": "1e-5",
                                "STOP": "1e300"},
                       defines={"DT": "1e-5"}),
        # every step of 0.01 s costs about 10 ms of computing
        "Slow2": build(out, "Slow2", source="types2", version=2, libs=libs,
                       replace={"EXPERIMENT": 'startTime="0" stopTime="100" stepSize="0.01"',
                                "DT": "1e-9", "STOP": "1e300"}, defines={"DT": "1e-9"}),
        # ends the simulation by itself at t = 0.45 s
        "Ending2": build(out, "Ending2", source="types2", version=2, libs=libs,
                         replace={**short, "STOP": "0.45"}, defines={"STOP_AT": "0.45"}),
        "Ball2": build(out, "Ball2", source="ball2", version=2, libs=libs),
        "Ball3": build(out, "Ball3", source="ball3", version=3, libs=libs),
        "Aero2": build(out, "Aero2", source="aero2", version=2, libs=libs),
        "AeroEnding2": build(out, "AeroEnding2", source="aero2", version=2, libs=libs,
                             defines={"STOP_AT": "0.25"}),
        # crash, hang, exit or end the simulation like the Reference FMUs' Stair (faulty*.c);
        # a plant of another tool that can fail the same ways (hover2.c)
        "Hover2": build(out, "Hover2", source="hover2", version=2, libs=libs),
        "Faulty2": build(out, "Faulty2", source="faulty2", version=2, libs=libs),
        "Faulty3": build(out, "Faulty3", source="faulty3", version=3, libs=libs),
        "Win2": build(out, "Win2", source="types2", version=2, replace=short, libs=libs,
                      folder="win64"),
    }
