"""The command line's guarantee: exit 0/1/2, 128 + the signal when interrupted, no traceback,
whole folders, checked outputs (an unexpected error, exit 70: tests/test_cli.py)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim_formation import atomic, cli
from cosim_formation.atomic import MARKER, exchange, output_lock, staged_folder

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
COMMAND = Path(sys.executable).parent / "cosim-formation"


def _analyze(out, capsys):
    code = cli.main(["analyze", "--out", str(out)])
    return code, capsys.readouterr().err


def test_out_that_is_a_file_or_under_a_file_is_refused_before_work(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out in (afile, afile / "sub"):
        code, err = _analyze(out, capsys)
        assert code == 2 and "Traceback" not in err and str(afile) in err
    assert afile.read_text() == "x"


def test_read_only_file_system_is_refused(tmp_path, capsys, monkeypatch):
    real = os.statvfs

    class ReadOnly:
        f_flag = os.ST_RDONLY

    monkeypatch.setattr(atomic.os, "statvfs",
                        lambda p: ReadOnly() if str(p) == str(tmp_path) else real(p))
    code, err = _analyze(tmp_path / "out", capsys)
    assert code == 2 and "read-only file system" in err
    assert not (tmp_path / "out").exists()


def test_a_folder_of_foreign_files_is_not_replaced(tmp_path, capsys):
    (tmp_path / "mine.txt").write_text("keep")
    code, err = _analyze(tmp_path, capsys)
    assert code == 2 and MARKER in err
    assert (tmp_path / "mine.txt").read_text() == "keep"


def test_a_second_writer_is_refused_naming_the_lock(tmp_path, capsys):
    out = tmp_path / "out"
    with output_lock(out) as lock:
        # another process holds it: a forked child tries
        child = subprocess.run([sys.executable, "-c",
                                "import sys; from cosim_formation import cli; "
                                f"sys.exit(cli.main(['analyze', '--out', {str(out)!r}]))"],
                               capture_output=True, text=True)
    assert child.returncode == 2
    assert str(lock) in child.stderr and f"pid {os.getpid()}" in child.stderr
    assert "Traceback" not in child.stderr and not out.exists()


@pytest.mark.parametrize("atomic_call", [True, False])
def test_the_folder_is_replaced_whole_and_stale_stages_removed(tmp_path, atomic_call,
                                                               monkeypatch):
    out = tmp_path / "out"
    with staged_folder(out) as stage:
        (stage / "old-figure.png").write_text("old")
        (stage / "summary.json").write_text("old")
    stale = tmp_path / ".out.stage-99999-dead"
    stale.mkdir()
    (stale / "timeseries.csv").write_text("half")
    if not atomic_call:
        monkeypatch.setattr(atomic, "_renameat2", lambda: None)
    with staged_folder(out) as stage:
        (stage / "summary.json").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "summary.json"]
    assert (out / "summary.json").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_exchange_is_one_call_where_the_kernel_has_it(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "new").write_text("")
    (b / "old").write_text("")
    one_call = exchange(a, b)
    assert (b / "new").exists() and (a / "old").exists()
    assert one_call == (atomic._renameat2() is not None) or not one_call


def test_a_failing_write_leaves_the_old_folder(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as stage:
        (stage / "summary.json").write_text("old")
    with pytest.raises(RuntimeError), staged_folder(out) as stage:
        (stage / "summary.json").write_text("new")
        raise RuntimeError("disk full")
    assert (out / "summary.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def _command(*args, **kwargs):
    return subprocess.Popen([str(COMMAND), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def _handlers_installed(pid):
    """True once the process catches SIGTERM (the console entry point's first act)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    caught = int(next(line.split()[1] for line in status.splitlines()
                      if line.startswith("SigCgt:")), 16)
    return bool(caught >> (signal.SIGTERM - 1) & 1)


def test_handlers_come_before_the_heavy_imports():
    code = ("import sys; sys.argv[0] = 'cosim-formation'; import signal, cosim_formation.cli; "
            "print(signal.getsignal(signal.SIGTERM).__name__, "
            "any(m in sys.modules for m in ('numpy', 'fmpy', 'matplotlib', 'pydantic')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.split() == ["_interrupt", "False"]


def test_a_signal_ends_a_command_with_128_plus_the_signal():
    assert [cli.signal_status(name) for name in ("SIGINT", "SIGHUP", "SIGPIPE", "SIGTERM")] \
        == [130, 129, 141, 143] == [128 + s for s in (signal.SIGINT, signal.SIGHUP,
                                                       signal.SIGPIPE, signal.SIGTERM)]
    assert (cli.EXIT_INTERRUPTED, cli.EXIT_PIPE) == (130, 141)


@pytest.mark.parametrize(("sig", "delay"), [(signal.SIGINT, 0.0), (signal.SIGINT, 0.3),
                                            (signal.SIGTERM, 0.1), (signal.SIGHUP, 0.6),
                                            (signal.SIGPIPE, 0.4)])
def test_a_signal_at_start_up_ends_quietly_with_128_plus_the_signal(sig, delay, tmp_path):
    """From the moment the handlers are in (the interpreter's own start-up is before)."""
    if not COMMAND.exists() or not Path("/proc/self/status").exists():
        pytest.skip("needs the console script and /proc")
    process = _command("analyze", "--out", str(tmp_path / "out"))
    deadline = time.monotonic() + 30
    while not _handlers_installed(process.pid) and time.monotonic() < deadline:
        time.sleep(0.001)
    time.sleep(delay)
    process.send_signal(sig)
    _, err = process.communicate(timeout=120)
    if process.returncode == 0:  # it was faster than the signal
        return
    assert process.returncode == 128 + sig, err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert not (tmp_path / "out").exists()


def test_output_into_a_closed_pipe_ends_quietly_with_141(plant_fmus, tmp_path):
    if not COMMAND.exists():
        pytest.skip("the console script is not installed")
    status = tmp_path / "status"
    result = subprocess.run(f"'{COMMAND}' fmu simulate '{plant_fmus['Nonlinear']}' "
                            f"--stop-time 20 | head -1; echo ${{PIPESTATUS[0]}} > '{status}'",
                            shell=True, executable="/bin/bash", capture_output=True,
                            text=True, timeout=120)
    assert result.stdout.startswith("time,") and result.stderr == ""
    assert status.read_text().strip() == "141"


@pytest.mark.parametrize("args", [
    ["fmu", "simulate", "X.fmu", "--stop-time", "nan"],
    ["fmu", "simulate", "X.fmu", "--stop-time", "inf"],
    ["fmu", "simulate", "X.fmu", "--stop-time", "1e12"],
    ["make-formation", "--delay", "nan", "--out", "f.toml"],
    ["make-formation", "--followers", "100000", "--topology", "mesh", "--out", "f.toml"],
    ["make-formation", "--spacing", "-1", "--out", "f.toml"],
])
def test_numbers_in_options_are_checked_before_arithmetic(args, tmp_path, capsys,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        cli.main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "expected a" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_a_mesh_with_too_many_links_is_refused(tmp_path, capsys):
    code = cli.main(["make-formation", "--followers", "500", "--topology", "mesh",
                     "--out", str(tmp_path / "f.toml")])
    assert code == 2 and "250000 links (allowed: at most" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_binary_file_is_an_input_error(tmp_path, capsys):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00\x81" * 20)
    for args in (["analyze", str(path), "--out", str(tmp_path / "out")],
                 ["compare-results", str(path), str(path)]):
        code = cli.main(args)
        err = capsys.readouterr().err
        assert code == 2 and "Traceback" not in err and cli.UNEXPECTED not in err
        assert f"{path}: not a UTF-8 text file" in err


def test_a_plant_with_a_broken_binary_is_an_input_error(plant_fmus, tmp_path, capsys):
    import zipfile

    broken = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(plant_fmus["Nonlinear"]) as src, \
            zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            dst.writestr(item, b"not a library" if item.filename.endswith(".so") else data)
    text = (SCENARIOS / "paper-table1.toml").read_text().replace(
        'plant = "LinearHover.fmu"', f'plant = "{broken}"')
    path = tmp_path / "s.toml"
    path.write_text(text)
    code = cli.main(["run", str(path), "--design", "from-plant", "--out", str(tmp_path / "o"),
                     "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and str(broken) in err and cli.UNEXPECTED not in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", [
    ["run", str(SCENARIOS / "paper-table1.toml")],
    ["fidelity", str(SCENARIOS / "paper-table1.toml")],
    ["analyze"],
    ["make-formation"],
    ["export-ssp", str(SCENARIOS / "ssp-formation.toml")],
    ["sweep", str(SCENARIOS / "campaigns" / "delay-loss-limit.toml")],
])
def test_every_command_checks_its_output_before_any_work(command, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    start = time.perf_counter()
    code = cli.main([*command, "--out", str(afile / "out")])
    err = capsys.readouterr().err
    assert code == 2 and f"{afile} is a file, not a folder" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    assert time.perf_counter() - start < 30  # refused before flying (Table 1 takes longer)


@pytest.mark.parametrize(("received", "status"), [("SIGHUP", 129), ("SIGTERM", 143)])
def test_a_signal_that_surfaces_as_another_error_is_still_the_interruption(
        received, status, tmp_path, capsys, monkeypatch):
    """A signal inside an import comes out as ImportError: it is still an interruption."""
    monkeypatch.setattr(cli, "RECEIVED", [received])
    code = cli.main(["run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == status
    assert f"interrupted ({received})" in err and "error" not in err
    assert not (tmp_path / "o").exists()


def test_an_unexpected_error_after_a_signal_is_the_interruption(tmp_path, capsys,
                                                                monkeypatch):
    """What a library raises when a signal lands inside it is no bug: no traceback file."""
    monkeypatch.setattr(cli, "RECEIVED", ["SIGTERM"])
    monkeypatch.setenv("COSIM_FORMATION_CACHE_DIR", str(tmp_path / "cache"))

    def wrapped(args):
        raise RuntimeError("the library's call was interrupted")

    monkeypatch.setattr("cosim_formation.scenario.catalog_cli.run", wrapped)
    code = cli.main(["scenarios"])
    err = capsys.readouterr().err
    assert code == 143 and "interrupted (SIGTERM)" in err and cli.UNEXPECTED not in err
    assert not (tmp_path / "cache").exists()


def test_the_sigint_handler_records_the_signal(monkeypatch):
    monkeypatch.setattr(cli, "RECEIVED", [])
    with pytest.raises(KeyboardInterrupt):
        cli._interrupt(signal.SIGINT, None)
    assert cli.RECEIVED == ["SIGINT"]
