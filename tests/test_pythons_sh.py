"""`.ci/pythons.sh`'s find_python: python3.X on PATH, else pyenv's newest 3.X.*, also when
pyenv itself is not on PATH (a clean shell), as run.sh, .ci/run and ./run.sh lock use it."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _interpreter(path: Path, *, works: bool = True) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\nexit 0\n" if works else "#!/bin/sh\nexit 1\n")
    path.chmod(0o755)


def _tools(tmp_path: Path) -> str:
    """A PATH with only the tools find_python runs (no python3.X of the machine's)."""
    tools = tmp_path / "tools"
    tools.mkdir(exist_ok=True)
    for name in ("find", "grep", "sort", "tail"):
        found = shutil.which(name)
        assert found is not None, name
        (tools / name).unlink(missing_ok=True)
        (tools / name).symlink_to(found)
    return str(tools)


def _find(minor: str, *, home: Path, path: str, pyenv_root: Path | None = None) -> str:
    env = {"HOME": str(home), "PATH": path}
    if pyenv_root is not None:
        env["PYENV_ROOT"] = str(pyenv_root)
    script = f". .ci/pythons.sh; find_python {minor}"
    done = subprocess.run([shutil.which("bash") or "bash", "-c", script], cwd=REPO, env=env,
                          capture_output=True, text=True, check=True)
    return done.stdout.strip()


def test_pyenvs_newest_version_is_found_without_pyenv_on_path(tmp_path):
    versions = tmp_path / ".pyenv" / "versions"
    for version in ("3.12.9", "3.12.10", "3.13.1"):
        _interpreter(versions / version / "bin" / f"python{version[:4]}")
    bare = _tools(tmp_path)  # neither pyenv nor any python3.X
    assert _find("3.12", home=tmp_path, path=bare) == str(
        versions / "3.12.10" / "bin" / "python3.12")
    assert _find("3.13", home=tmp_path, path=bare) == str(
        versions / "3.13.1" / "bin" / "python3.13")
    assert _find("3.14", home=tmp_path, path=bare) == ""
    root = tmp_path / "elsewhere"
    _interpreter(root / "versions" / "3.12.2" / "bin" / "python3.12")
    assert _find("3.12", home=tmp_path, path=bare, pyenv_root=root) == str(
        root / "versions" / "3.12.2" / "bin" / "python3.12")


def test_path_comes_first_and_a_broken_interpreter_is_skipped(tmp_path):
    on_path = tmp_path / "bin"
    _interpreter(on_path / "python3.12")
    _interpreter(tmp_path / ".pyenv" / "versions" / "3.12.10" / "bin" / "python3.12")
    path = f"{on_path}:{_tools(tmp_path)}"
    assert _find("3.12", home=tmp_path, path=path) == str(on_path / "python3.12")
    _interpreter(on_path / "python3.12", works=False)
    assert _find("3.12", home=tmp_path, path=path) == str(
        tmp_path / ".pyenv" / "versions" / "3.12.10" / "bin" / "python3.12")
