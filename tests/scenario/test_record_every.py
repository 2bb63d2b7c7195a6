"""``[simulation] record_every``: a decimated record is every N-th row of the full one."""

import copy

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation.errors import ScenarioError
from cosim_formation.report import formation_error
from cosim_formation.scenario import fly, load_scenario


def test_every_nth_row_is_recorded_and_the_metrics_see_those_rows(linear_fmu, write):
    data = base_scenario(linear_fmu, stop_time=6.0)
    full, _, _, error = fly(load_scenario(write(data)))
    assert error is None
    data = copy.deepcopy(data)
    data["simulation"]["record_every"] = 7
    sparse, _, _, _ = fly(load_scenario(write(data, "sparse.toml")))
    np.testing.assert_array_equal(sparse.time, full.time[::7])
    for name, values in full.signals.items():
        np.testing.assert_array_equal(sparse.signals[name], values[::7], err_msg=name)
    np.testing.assert_array_equal(formation_error(sparse, "follower1"),
                                  formation_error(full, "follower1")[::7])


@pytest.mark.parametrize("value", [0, -3, 2.5, True])
def test_record_every_must_be_a_whole_number_of_steps(linear_fmu, write, value):
    data = base_scenario(linear_fmu, stop_time=1.0)
    data["simulation"]["record_every"] = value
    with pytest.raises(ScenarioError, match="record_every"):
        load_scenario(write(data))
