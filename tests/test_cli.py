"""The command line dispatches to its sub-commands and never shows a traceback."""

import subprocess
import sys

import pytest

from cosim_formation import cli


def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out


def test_unknown_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["no-such-command"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_console_script_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "cosim_formation.cli", "--version"],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 0
    assert "cosim-formation" in proc.stdout


def test_the_progress_bar_is_drawn_only_on_a_terminal(monkeypatch):
    import io
    import os

    from cosim_formation.options import show_progress

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not show_progress(no_progress=False)      # a file or a pipe: no bar
    leader, follower = os.openpty()
    with os.fdopen(follower, "w") as terminal:
        monkeypatch.setattr(sys, "stderr", terminal)
        assert show_progress(no_progress=False)
        assert not show_progress(no_progress=True)   # --no-progress wins
    os.close(leader)


def test_a_run_into_a_pipe_writes_no_progress_bar(tmp_path, plant_fmus):
    out = subprocess.run(
        [sys.executable, "-m", "cosim_formation.cli", "run", "paper-table1", "--stop-time",
         "40", "--no-figures", "--out", str(tmp_path / "run"),
         "--fmu-dir", str(plant_fmus["LinearHover"].parent)],
        capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "step/s" not in out.stderr and "\r" not in out.stderr
