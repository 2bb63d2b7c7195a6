"""The command line dispatches to its sub-commands; an unexpected error exits 70 with one
line, its traceback written to a file (or, with --debug, to stderr)."""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from cosim_formation import cli
from cosim_formation.cachedir import ENV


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


def _a_bug(monkeypatch):
    """``scenarios`` raises what no code of the package foresees."""
    def divide_by_zero(args):
        return 1 / 0

    monkeypatch.setattr("cosim_formation.scenario.catalog_cli.run", divide_by_zero)


def _traceback_file(line: str) -> Path:
    return Path(line.rpartition("; the traceback is in ")[2])


def test_an_unexpected_error_exits_70_with_one_line_and_its_traceback_in_a_file(
        tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(ENV, str(tmp_path / "cache"))
    _a_bug(monkeypatch)
    code = cli.main(["scenarios", "--to", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == cli.EXIT_BUG == 70 and captured.out == ""
    [line] = captured.err.splitlines()
    assert line.startswith(f"cosim-formation scenarios: {cli.UNEXPECTED} (a bug): "
                           "ZeroDivisionError: division by zero; the traceback is in ")
    path = _traceback_file(line)
    assert path.parent == tmp_path / "cache" / cli.CRASHES
    assert path.name.startswith("crash-") and path.name.endswith(f"-{os.getpid()}.txt")
    text = path.read_text(encoding="utf-8")
    assert f"command: cosim-formation scenarios --to {tmp_path}" in text
    assert "Traceback (most recent call last):" in text
    assert "in divide_by_zero" in text and "return 1 / 0" in text
    assert text.rstrip().endswith("ZeroDivisionError: division by zero")
    assert path.stat().st_mode & 0o777 == 0o600
    # a second one in the same second gets a file of its own
    assert cli.main(["scenarios"]) == 70
    assert _traceback_file(capsys.readouterr().err.strip()) != path


def test_with_the_cache_off_the_traceback_goes_to_the_temporary_folder(
        tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(ENV, "off")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    _a_bug(monkeypatch)
    assert cli.main(["scenarios"]) == 70
    path = _traceback_file(capsys.readouterr().err.strip())
    assert path.parent == tmp_path and path.name.startswith("cosim-formation-crash-")
    assert "ZeroDivisionError" in path.read_text(encoding="utf-8")


def test_a_cache_that_cannot_be_written_falls_back_to_the_temporary_folder(
        tmp_path, monkeypatch, capsys):
    (tmp_path / "afile").write_text("x")
    monkeypatch.setenv(ENV, str(tmp_path / "afile"))  # crashes/ cannot be made in a file
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    _a_bug(monkeypatch)
    assert cli.main(["scenarios"]) == 70
    assert _traceback_file(capsys.readouterr().err.strip()).parent == tmp_path / "tmp"


def test_with_no_folder_to_write_to_the_traceback_goes_to_stderr(tmp_path, monkeypatch,
                                                                 capsys):
    monkeypatch.setattr(cli, "crash_folders", lambda: [tmp_path / "afile" / "crashes"])
    (tmp_path / "afile").write_text("x")
    _a_bug(monkeypatch)
    assert cli.main(["scenarios"]) == 70
    err = capsys.readouterr().err
    assert "Traceback (most recent call last):" in err and "in divide_by_zero" in err
    assert err.splitlines()[-1].endswith("no file could hold the traceback (above)")


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_prints_the_traceback_instead(where, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(ENV, str(tmp_path / "cache"))
    _a_bug(monkeypatch)
    args = ["--debug", "scenarios"] if where == "before" else ["scenarios", "--debug"]
    assert cli.main(args) == 70
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):")
    assert "in divide_by_zero" in err and "return 1 / 0" in err
    assert err.splitlines()[-1] == (f"cosim-formation scenarios: {cli.UNEXPECTED} (a bug): "
                                    "ZeroDivisionError: division by zero")
    assert not (tmp_path / "cache" / cli.CRASHES).exists()


def test_debug_changes_nothing_else(tmp_path, capsys):
    """Accepted by every command and action; a bad input is still one line and exit 2."""
    assert cli.main(["--debug", "scenarios"]) == 0
    assert "paper-table1" in capsys.readouterr().out
    missing = str(tmp_path / "missing.fmu")
    for args in (["--debug", "fmu", "info", missing], ["fmu", "info", missing, "--debug"]):
        assert cli.main(args) == 2
        err = capsys.readouterr().err
        assert missing in err and "Traceback" not in err and len(err.splitlines()) == 1
