"""One error hierarchy: every error raised on purpose comes from errors.py."""

import pytest

from cosim_formation import errors
from cosim_formation.blocks import Channel, FormationGeometry, Link, Stream


def test_the_errors_defined_elsewhere_before_are_those_of_errors_py():
    from cosim_formation.master import BlockFailedError
    from cosim_formation.ssp.crosscheck import ResultFileError
    from cosim_formation.ssp.loader import SspError

    assert BlockFailedError is errors.BlockFailedError
    assert SspError is errors.SspError
    assert ResultFileError is errors.ResultFileError
    for cls in (BlockFailedError, SspError, ResultFileError, errors.BlockParameterError):
        assert issubclass(cls, errors.CosimError)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"relay": "flood"}, "relay policy 'flood'"),
    ({"links": [Link("L", "X")]}, "names unknown vehicle 'X'"),
    ({"taps": [("A", "A")]}, "must name two different vehicles"),
])
def test_a_channel_with_bad_parameters_raises_the_projects_error(kwargs, message):
    options = {"vehicles": ("L", "A"), "streams": [Stream("s", 1, None)],
               "links": [Link("L", "A")], "taps": [("A", "L")], "initial": {}, "step": 0.1}
    with pytest.raises(errors.BlockParameterError, match=message):
        Channel("ch", **{**options, **kwargs})


def test_a_formation_geometry_with_bad_parameters_raises_the_projects_error():
    with pytest.raises(errors.BlockParameterError, match="increase strictly"):
        FormationGeometry("geo", schedule=[(0.0, {"f": [1, 0, 0]}), (0.0, {"f": [2, 0, 0]})])
    with pytest.raises(errors.BlockParameterError, match="empty"):
        FormationGeometry("geo", schedule=[])
