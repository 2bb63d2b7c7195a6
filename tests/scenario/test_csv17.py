"""The C formatter of the 17-digit CSV writes Python's '%.17g', byte for byte."""

from __future__ import annotations

import io

import numpy as np
import pytest

from cosim_formation.policy import ENV as POLICY_ENV
from cosim_formation.results import csv17, write_csv

pytestmark = pytest.mark.skipif(not csv17.available(), reason="no C compiler here")


def python_rows(table: np.ndarray) -> str:
    """The reference: numpy.savetxt at '%.17g' (Python's % operator per number)."""
    buf = io.StringIO()
    np.savetxt(buf, table, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def edge_values() -> np.ndarray:
    """Zeros, infinities, NaNs, the range ends, powers of two and ten, their neighbours."""
    special = [0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, 2.2250738585072014e-308,
               1.7976931348623157e308, 0.1, 0.5, 1.0 / 3.0, 2.0 ** 53, 2.0 ** 53 + 2]
    tens = 10.0 ** np.arange(-25, 26)
    twos = 2.0 ** np.arange(-1074, 1024)
    base = np.concatenate([special, tens, twos, np.arange(-300, 300) * 0.01])
    with np.errstate(over="ignore"):  # the neighbours of the largest float are infinite
        near = np.concatenate([np.nextafter(base, np.inf), np.nextafter(base, -np.inf)])
    return np.concatenate([base, -base, near])


def test_edge_values_are_formatted_as_python_does():
    values = edge_values().reshape(-1, 1)
    assert "".join(csv17.csv17_chunks(values)) == python_rows(values)


@pytest.mark.parametrize("seed", range(3))
def test_random_numbers_of_every_magnitude_are_formatted_as_python_does(seed):
    rng = np.random.default_rng(seed)
    bits = rng.integers(0, 2 ** 63, size=30_000, dtype=np.int64).view(np.float64)
    scaled = rng.standard_normal(30_000) * 10.0 ** rng.integers(-18, 19, 30_000)
    table = np.concatenate([bits, -bits, scaled]).reshape(-1, 6)
    assert "".join(csv17.csv17_chunks(table)) == python_rows(table)


def test_ties_at_the_seventeenth_digit_round_to_even():
    # k * 2^-20 has at most 20 decimals: many are exactly half way at 17 digits
    values = (np.arange(1, 40_001) * 2.0 ** -20 + 1.0).reshape(-1, 4)
    text = "".join(csv17.csv17_chunks(values))
    assert text == python_rows(values)


def test_chunks_cover_every_row(monkeypatch):
    monkeypatch.setattr(csv17, "CHUNK", 7)
    table = np.arange(60.0).reshape(20, 3) / 7.0
    parts = list(csv17.csv17_chunks(table))
    assert len(parts) == 10 and "".join(parts) == python_rows(table)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_chunks_formatted_by_threads_come_in_order(monkeypatch, threads):
    monkeypatch.setattr(csv17, "CHUNK", 11)
    monkeypatch.setattr(csv17, "THREADS", threads)
    rng = np.random.default_rng(threads)
    table = rng.standard_normal((301, 4)) * 10.0 ** rng.integers(-30, 30, (301, 4))
    parts = list(csv17.csv17_chunks(table))
    assert len(parts) == 151 and "".join(parts) == python_rows(table)


def test_a_formatter_error_reaches_the_caller(monkeypatch):
    monkeypatch.setattr(csv17, "CHUNK", 4)
    monkeypatch.setattr(csv17, "THREADS", 2)

    class Failing:
        def cf_format_rows(self, *args):
            raise MemoryError("no buffer")

    chunks = csv17._chunks(Failing(), np.ones((20, 2)))
    with pytest.raises(MemoryError, match="no buffer"):
        list(chunks)


def test_off_keeps_numpy_savetxt_with_the_same_bytes(tmp_path, monkeypatch):
    rng = np.random.default_rng(3)
    values = rng.normal(size=(200, 5)) * 10.0 ** rng.integers(-20, 20, (200, 5))
    time = np.arange(200) * 0.01
    fast = write_csv(tmp_path / "fast.csv", time=time, columns=list("abcde"), values=values)
    monkeypatch.setenv(POLICY_ENV["csv"], "numpy")
    assert csv17.csv17_chunks(values) is None
    plain = write_csv(tmp_path / "plain.csv", time=time, columns=list("abcde"), values=values)
    assert fast.read_bytes() == plain.read_bytes()
    empty = write_csv(tmp_path / "e.csv", time=time[:0], columns=["a"], values=values[:0, :1])
    assert empty.read_text() == "time,a\n"


def test_a_run_writes_with_its_policys_formatter_and_says_which(linear_fmu, write, tmp_path,
                                                                monkeypatch):
    """run_scenario(policy=...) chose the formatter by the environment, and said nothing."""
    from scenario_files import base_scenario

    from cosim_formation.errors import CompileError
    from cosim_formation.policy import ExecutionPolicy
    from cosim_formation.scenario import load_scenario
    from cosim_formation.scenario.run import run_scenario

    loaded = load_scenario(write(base_scenario(linear_fmu, stop_time=0.5)))
    monkeypatch.setenv(POLICY_ENV["csv"], "c")
    outcomes = {csv: run_scenario(loaded, out_dir=tmp_path / csv, figures=False,
                                  policy=ExecutionPolicy(csv=csv)) for csv in ("c", "numpy")}
    assert outcomes["numpy"].summary["provenance"]["csv"] == {
        "asked": "numpy", "ran": "numpy", "reason": None}
    assert outcomes["c"].summary["provenance"]["csv"] == {"asked": "c", "ran": "c",
                                                          "reason": None}
    series = [(tmp_path / csv / "timeseries.csv").read_bytes() for csv in ("c", "numpy")]
    assert series[0] == series[1]

    def no_compiler(*args, **kwargs):
        raise CompileError("no C compiler")

    monkeypatch.setattr(csv17, "library", no_compiler)
    fallen = run_scenario(loaded, out_dir=tmp_path / "fallen", figures=False,
                          policy=ExecutionPolicy(csv="c")).summary["provenance"]["csv"]
    assert fallen["asked"] == "c" and fallen["ran"] == "numpy"
    assert "no C compiler" in fallen["reason"]
    assert (tmp_path / "fallen" / "timeseries.csv").read_bytes() == series[0]
    few = run_scenario(loaded, out_dir=tmp_path / "few", figures=False, digits=6,
                       policy=ExecutionPolicy(csv="numpy")).summary["provenance"]["csv"]
    assert few == {"asked": "numpy", "ran": "numpy", "reason": None}
