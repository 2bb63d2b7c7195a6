"""The convergence study and the run's error estimate on short flights.

Theory: inputs held over each macro step and Euler integrators make the sampled loop
first-order accurate in h against the continuous loop; the observed order must lie within
ORDER_BAND of 1 on these short flights (measured: 0.99-1.01).
"""

import json

import numpy as np
import pytest
from accuracy_files import scenario

from cosim_formation.accuracy.convergence import THEORETICAL_ORDER, run_study, step_for
from cosim_formation.accuracy.reference import ContinuousLoop
from cosim_formation.cli import main
from cosim_formation.scenario import load_scenario, run_scenario

ORDER_BAND = 0.1
STEPS = (0.02, 0.01, 0.005)


def short(plant, stop=2.0, **changes):
    data = scenario(plant)
    data["simulation"].update(stop_time=stop, **changes)
    return data


@pytest.mark.parametrize("kind", ["LinearHover", "Nonlinear"])
def test_observed_order_is_the_theoretical_one(kind, plant_fmus, write):
    loaded = load_scenario(write(short(plant_fmus[kind])))
    study = run_study(loaded, steps=STEPS, algorithms=("jacobi", "gauss-seidel"))
    assert study.plant == ("linear" if kind == "LinearHover" else "nonlinear")
    for algorithm in ("jacobi", "gauss-seidel"):
        rows = study.rows_of(algorithm)
        assert [r.step for r in rows] == list(STEPS)
        assert abs(study.orders[algorithm] - THEORETICAL_ORDER) < ORDER_BAND
        for r in rows[1:]:
            assert abs(r.order_reference - THEORETICAL_ORDER) < ORDER_BAND
        # against the finest flight: the differences shrink too
        assert rows[0].error_finest > 1.8 * rows[1].error_finest > 0.0
        assert rows[-1].error_finest is None
        assert rows[0].error_reference > 1e-4  # the error is measurable
    # the two algorithms are different co-simulations of the same loop
    jac, gs = study.rows_of("jacobi")[0], study.rows_of("gauss-seidel")[0]
    assert jac.error_reference != pytest.approx(gs.error_reference, rel=1e-3)
    target = step_for(study, "jacobi", target=study.rows_of("jacobi")[1].error_reference * 1.01)
    assert target["studied"] == STEPS[1]
    assert target["extrapolated"] == pytest.approx(STEPS[1], rel=0.1)


def test_estimate_error_agrees_with_the_continuous_reference(linear_fmu, write, tmp_path):
    loaded = load_scenario(write(short(linear_fmu, stop=3.0)))
    outcome = run_scenario(loaded, out_dir=tmp_path / "out", figures=False,
                           estimate_error=True)
    estimate = outcome.summary["error_estimate"]
    saved = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert saved["error_estimate"] == estimate and estimate["half_step"] == 0.005
    solution = ContinuousLoop(loaded, plant="linear").solve()
    record = outcome.record
    for v in ("leader", "follower1"):
        flown = record.stack(v, ("plant_x", "plant_y", "plant_z"))
        err = np.linalg.norm(flown - solution.positions(v, record.time), axis=1)
        got = estimate["vehicles"][v]
        # Richardson's estimate of a first-order method: within 10 % of the true error
        assert got["position_error"] == pytest.approx(err.max(), rel=0.1)
        assert got["time"] == pytest.approx(record.time[err.argmax()], abs=0.05)


def test_convergence_command_writes_the_table_json_and_figure(linear_fmu, write, tmp_path,
                                                              capsys):
    path = write(short(linear_fmu, stop=1.0))
    out = tmp_path / "conv"
    code = main(["convergence", str(path), "--steps", "0.02", "0.01", "--algorithm",
                 "jacobi", "gauss-seidel", "--out", str(out)])
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == [".cosim-formation", "convergence.csv",
                                                     "convergence.json", "convergence.png"]
    data = json.loads((out / "convergence.json").read_text())
    assert set(data["observed_order"]) == {"jacobi", "gauss-seidel"}
    assert len(data["rows"]) == 4 and data["target"]["jacobi"]["target"] == 1e-3
    lines = (out / "convergence.csv").read_text().splitlines()
    assert lines[0].startswith("algorithm,step,steps,error_reference") and len(lines) == 5
    assert "observed order" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "message"), [
    (["--steps", "0.02", "0.015"], "not whole multiples of the finest step"),
    (["--steps", "0.04", "0.008"], "links[0].delay_states: 0.3 s is not a whole number"),
    (["--steps", "0.02"], "at least two different steps"),
    (["--steps", "0.02", "-0.01"], "--steps: every step must be a positive"),
])
def test_convergence_refuses_steps_that_do_not_fit(args, message, linear_fmu, write,
                                                   tmp_path, capsys):
    out = tmp_path / "conv"
    code = main(["convergence", str(write(short(linear_fmu, stop=1.0))), *args,
                 "--out", str(out)])
    assert code == 2 and not out.exists()
    assert message in capsys.readouterr().err


def test_estimate_error_refuses_delays_that_are_not_whole_steps(linear_fmu, write, tmp_path,
                                                               capsys):
    data = short(linear_fmu, stop=1.0)
    data["links"][0]["delay_states"] = 0.305
    out = tmp_path / "run"
    code = main(["run", str(write(data)), "--out", str(out), "--no-progress",
                 "--no-figures", "--estimate-error"])
    assert code == 2 and not out.exists()
    assert "links[0].delay_states: 0.305 s is not a whole number" in capsys.readouterr().err


def test_summary_states_the_algorithm_and_the_gauss_seidel_order(linear_fmu, write, tmp_path):
    loaded = load_scenario(write(short(linear_fmu, stop=0.5, algorithm="gauss-seidel")))
    master = run_scenario(loaded, out_dir=tmp_path / "gs", figures=False).summary["master"]
    assert master["algorithm"] == "gauss-seidel" and master["step"] == 0.01
    order = master["order"]
    assert order.index("channel") < order.index("leader__plant") < order.index("leader__out") \
        < order.index("followers__ctrl") < order.index("follower1__in")


def test_convergence_needs_the_reference_plant_for_an_unknown_fmu(plant_fmus, write, tmp_path,
                                                                  capsys):
    data = short(plant_fmus["LinearHover"], stop=1.0)
    data["vehicles"][1]["plant"] = str(plant_fmus["HighFidelity"])
    out = tmp_path / "conv"
    code = main(["convergence", str(write(data)), "--steps", "0.02", "0.01", "--out",
                 str(out)])
    assert code == 2 and not out.exists()
    assert "give the reference plant (allowed: linear, nonlinear)" in capsys.readouterr().err
