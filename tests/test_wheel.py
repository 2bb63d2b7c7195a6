"""The built wheel works where it is installed: from an empty folder, every example of
every ``--help`` and of the README runs as written (it builds the FMUs from the Modelica
package it carries, flies the shipped scenarios by name, ...), in the order of
``cli.EXAMPLE_ORDER``; only an example that says after ``#`` what the user must bring (a
server, a file of their own) is left out. The ``COMMAND --help`` examples run in one
process of the installed package (one start-up instead of one per command)."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from cosim_formation.cli import COMMANDS, EXAMPLE_ORDER, EXAMPLES, MAIN_EXAMPLES, main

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


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A venv with the wheel built from this tree installed (built once per module)."""
    tmp = tmp_path_factory.mktemp("wheel")
    return _venv(tmp, _build_wheel(tmp))


def readme_examples(text: str) -> list[str]:
    """The ``cosim-formation`` lines of the README's code blocks, and its inline ones."""
    found = []
    for block in re.findall(r"^```\w*\n(.*?)^```$", text, flags=re.M | re.S):
        found += [line.strip() for line in block.splitlines()
                  if line.strip().startswith("cosim-formation ")]
    found += re.findall(r"`(cosim-formation [^`]+)`", text)
    return found


def examples() -> list[str]:
    """Every example, once, in the order they run (see the module docstring)."""
    lines = [*MAIN_EXAMPLES, *(e for group in EXAMPLES.values() for e in group),
             *readme_examples((REPO / "README.md").read_text(encoding="utf-8"))]
    expanded = []
    for line in lines:  # COMMAND stands for each command
        expanded += [line.replace("COMMAND", c) for c in COMMANDS] if "COMMAND" in line \
            else [line]
    unique = list(dict.fromkeys(shlex.join(shlex.split(e, comments=True))
                                for e in expanded if not _needs(e)))

    def rank(example: str) -> int:
        words = example.split()
        return -1 if "--help" in words else EXAMPLE_ORDER.index(words[1])

    return sorted(unique, key=rank)


def _needs(example: str) -> bool:
    """An example that says what the user must bring (``# needs ...``): left out."""
    return "# needs" in example


def test_every_example_runs_from_an_empty_folder_with_the_wheel(installed, tmp_path):
    venv = installed
    empty = tmp_path / "empty"
    empty.mkdir()
    exe = str(venv / "bin" / "cosim-formation")

    def cli(*args: str) -> str:
        done = subprocess.run([exe, *args], cwd=empty, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, f"cosim-formation {shlex.join(args)}: {done.stderr}"
        return done.stdout

    where = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import cosim_formation; print(cosim_formation.__file__)"],
                           cwd=empty, capture_output=True, text=True, check=True).stdout
    assert Path(where.strip()).is_relative_to(venv)  # the wheel's copy, not the clone's
    ran = examples()
    assert any("--scheduler" in e for g in EXAMPLES.values() for e in g)  # one left out
    helps = [shlex.split(e)[1:] for e in ran if e.endswith(" --help")]
    script = ("import contextlib, io, sys\nfrom cosim_formation.cli import main\n"
              f"for args in {helps!r}:\n"
              "    out = io.StringIO()\n"
              "    with contextlib.redirect_stdout(out):\n"
              "        try:\n            main(args)\n"
              "        except SystemExit as done:\n            assert done.code == 0, args\n"
              "    assert 'examples:' in out.getvalue(), args\n")
    subprocess.run([str(venv / "bin" / "python"), "-c", script], cwd=empty, check=True,
                   timeout=300)
    for example in ran:
        if not example.endswith(" --help"):
            cli(*shlex.split(example)[1:])
    assert "cosim-formation run paper-table1" in ran and len(ran) > 30
    assert sorted(p.name for p in (empty / "fmus").glob("*.fmu")) == [
        "HighFidelity.fmu", "LinearHover.fmu", "Nonlinear.fmu"]
    installed_run = (empty / "results" / "paper-table1" / "timeseries.csv").read_bytes()
    # the same flight from the clone, on the same FMUs: the same bytes
    out = tmp_path / "clone"
    assert main(["run", str(REPO / "scenarios" / "paper-table1.toml"), "--no-figures",
                 "--no-progress", "--fmu-dir", str(empty / "fmus"), "--out", str(out)]) == 0
    assert (out / "timeseries.csv").read_bytes() == installed_run
    assert (empty / "my-scenarios" / "paper-table1.toml").read_bytes() == \
        (REPO / "scenarios" / "paper-table1.toml").read_bytes()
