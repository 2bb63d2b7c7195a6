"""The built wheel works where it is installed: from an empty folder, it builds the FMUs
from the Modelica package it carries and flies the paper's Table 1 by name."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from cosim_formation.cli import main

REPO = Path(__file__).resolve().parents[1]
#: what a wheel is built from
SOURCES = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "src", "modelica",
           "scenarios")
NO_INDEX = ("No matching distribution", "Could not find a version",
            "Failed to establish a new connection", "Network is unreachable")


def _build_wheel(tmp: Path) -> Path:
    """Build from a copy of the sources (the clone gets no build/ or egg-info)."""
    src = tmp / "source"
    src.mkdir()
    for name in SOURCES:
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, src / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(REPO / name, src / name)
    # first with this environment's setuptools (offline), else in pip's isolated build
    for isolation in (["--no-build-isolation"], []):
        done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                               *isolation, "-w", str(tmp / "dist"), str(src)],
                              capture_output=True, text=True)
        if done.returncode == 0:
            break
    else:
        if any(s in done.stdout + done.stderr for s in NO_INDEX):
            pytest.skip("the wheel's build requirement (setuptools) cannot be had "
                        "without a package index")
        raise AssertionError(done.stdout + done.stderr)
    (wheel,) = (tmp / "dist").glob("cosim_formation-*.whl")
    return wheel


def _venv(tmp: Path, wheel: Path) -> Path:
    """A fresh venv with the wheel, seeing this environment's dependencies (a .pth file;
    its editable install of this package is not seen: .pth lines add no site folder)."""
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    purelib = Path(subprocess.run(
        [str(venv / "bin" / "python"), "-c",
         "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True).stdout.strip())
    paths = dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]])
    (purelib / "dependencies.pth").write_text("\n".join(paths) + "\n")
    subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--no-deps",
                    "--no-index", "-q", str(wheel)], check=True, capture_output=True)
    return venv


def test_installed_wheel_flies_table1_from_an_empty_folder(tmp_path):
    wheel = _build_wheel(tmp_path)
    venv = _venv(tmp_path, wheel)
    empty = tmp_path / "empty"
    empty.mkdir()
    exe = str(venv / "bin" / "cosim-formation")

    def cli(*args: str) -> str:
        done = subprocess.run([exe, *args], cwd=empty, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    where = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import cosim_formation; print(cosim_formation.__file__)"],
                           cwd=empty, capture_output=True, text=True, check=True).stdout
    assert Path(where.strip()).is_relative_to(venv)  # the wheel's copy, not the clone's
    assert "paper-table1 " in cli("scenarios")
    cli("build-fmus")
    assert sorted(p.name for p in (empty / "fmus").glob("*.fmu")) == [
        "HighFidelity.fmu", "LinearHover.fmu", "Nonlinear.fmu"]
    cli("run", "paper-table1", "--stop-time", "40", "--no-figures", "--no-progress")
    installed = (empty / "results" / "paper-table1" / "timeseries.csv").read_bytes()
    # the same flight from the clone, on the same FMUs: the same bytes
    out = tmp_path / "clone"
    assert main(["run", str(REPO / "scenarios" / "paper-table1.toml"), "--stop-time", "40",
                 "--no-figures", "--no-progress", "--fmu-dir", str(empty / "fmus"),
                 "--out", str(out)]) == 0
    assert (out / "timeseries.csv").read_bytes() == installed
    cli("scenarios", "--copy", "paper-table1")
    assert (empty / "paper-table1.toml").read_bytes() == \
        (REPO / "scenarios" / "paper-table1.toml").read_bytes()
