"""The FMI seam used as a stepping loop in C would use it: raw functions, value-reference
runs, the raw do-step, and state save/restore, the same for FMI 2.0 and 3.0."""

import shutil

import fmpy
import numpy as np
import pytest

from cosim_formation.fmu.description import load_description, variables_by_name
from cosim_formation.fmu.slave import Slave2, Slave3
from cosim_formation.fmu.slave_factory import make_slave


@pytest.fixture(params=["Mock2", "Types3"])
def slave(request, mock_fmus, c_fmus):
    path = mock_fmus[2] if request.param == "Mock2" else c_fmus["Types3"]
    md = load_description(path)
    unzip = fmpy.extract(str(path))
    s = make_slave(block="s", description=md, unzip_dir=unzip)
    s.instantiate()
    s.initialize(t0=0.0, tolerance=None, values=[])
    yield s, variables_by_name(md)
    s.terminate(0.0)
    s.free()
    shutil.rmtree(unzip, ignore_errors=True)


def test_raw_runs_and_do_step_integrate_x_dot_u(slave):
    s, var = slave
    assert isinstance(s, Slave3 if s.version == 3 else Slave2)
    u, xy = np.array([1.5]), np.zeros(1)
    (_, set_fn), (_, get_fn) = s.float_functions()
    ins = s.float_runs([(u.ctypes.data, var["u"].valueReference, 1)])
    outs = s.float_runs([(xy.ctypes.data, var["x"].valueReference, 1)])
    assert len(ins) == len(outs) == 1
    call = s.step_call()
    assert call.native
    h = 0.1
    for k in range(10):
        assert all(set_fn(*a) == 0 for a in ins)
        call.time.value, call.step.value = k * h, h
        assert call.function(*call.args) == 0 and not call.terminate.value
    assert all(get_fn(*a) == 0 for a in outs)
    assert xy[0] == pytest.approx(1.5, rel=1e-12)


def test_adjacent_memory_is_one_run(slave):
    s, var = slave
    buf = np.zeros(2)
    runs = s.float_runs([(buf.ctypes.data, var["x"].valueReference, 1),
                         (buf.ctypes.data + 8, var["u"].valueReference, 1)])
    assert len(runs) == 1


def test_state_save_and_restore_through_the_seam(slave):
    s, var = slave
    if s.version == 3:   # Types3 declares no canGetAndSetFMUState
        assert not s.can_save_state()
        return
    assert s.can_save_state()
    s.setter(var["u"].type, [var["u"].valueReference], 1)([2.0])
    get_x = s.getter(var["x"].type, [var["x"].valueReference], 1)
    s.do_step(0.0, 0.5)
    saved = s.get_state()
    s.do_step(0.5, 0.5)
    assert get_x() == pytest.approx([2.0])
    s.set_state(saved)
    assert get_x() == pytest.approx([1.0])
