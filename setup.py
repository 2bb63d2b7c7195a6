"""Build step that setuptools cannot declare: the wheel carries modelica/ and scenarios/.

The source tree keeps the Modelica package and the scenarios at the top level (where a
clone's user edits them); an installed wheel finds its copies in ``cosim_formation/data/``
(see ``cosim_formation.resources``). Everything else is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
#: top-level folders copied into the package as data
DATA = ("modelica", "scenarios")


class BuildPyWithData(build_py):
    """build_py, then copy :data:`DATA` into ``cosim_formation/data/`` of the build."""

    def run(self) -> None:
        super().run()
        target = Path(self.build_lib) / "cosim_formation" / "data"
        for name in DATA:
            shutil.copytree(ROOT / name, target / name, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


setup(cmdclass={"build_py": BuildPyWithData})
