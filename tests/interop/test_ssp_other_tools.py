"""The SSP package in the other tools installed here, with no parameter set.

- fmpy's ``simulate_ssp`` (FMI 2.0 packages; it ignores ParameterBindings and the default
  experiment) flies the scenario, because every FMU carries its component's values as its
  own defaults. It steps every FMU at one rate h and passes values once per step, after
  the steps, so each FMU with direct feedthrough in a chain answers a step late: the
  difference to our master is that algorithm's, not zero: within 1 cm on the vehicles'
  positions (their plants') on Table 1; more on the inputs and PWM values, which jump at
  the events a step late, and on the measured positions at the first step, where fmpy's
  connectors start at 0 instead of the FMUs' initial outputs.
- The SSD and every .ssv of the package validate against the SSP 1.0 schemas (those
  fmpy ships), with lxml.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest
from ssp_support import export, fmpy_ssp_difference, loaded_from, plant_positions, scenario_record

from short_flights import short

REPO = Path(__file__).resolve().parents[2]
#: fmpy's one exchange per step against our master, m (Table 1: its algorithm's band)
CENTIMETRE = 0.01


@pytest.fixture(scope="module")
def table1(tmp_path_factory, plant_fmus, package_fmus):
    """Table 1 (short) as a package: (system, package, our master's record)."""
    import tomllib

    folder = tmp_path_factory.mktemp("table1")
    data = short(tomllib.loads((REPO / "scenarios" / "paper-table1.toml").read_text()))
    loaded = loaded_from(data, folder / "paper-table1.toml", plant_fmus)
    system = export(loaded, package_fmus, folder / "paper-table1.ssp")
    return system, folder / "paper-table1.ssp", scenario_record(loaded)


def test_fmpy_simulate_ssp_flies_table1_without_a_parameter_set(table1):
    system, ssp, record = table1
    diff = fmpy_ssp_difference(system, ssp, record, plant_positions(record))
    print(f"fmpy simulate_ssp on Table 1 (short), the plants' positions: {diff}")
    assert diff.compared == 3 * len(record.vehicles)
    assert diff.error <= CENTIMETRE, diff
    # not a flight at the origin: the leader flies towards x = 0.4 m
    assert record.signals["leader.x"][-1] - record.signals["leader.x"][0] > 0.05
    # and not our master's exchange: the one-step answers show
    assert diff.error > 1e-6


def test_the_ssd_and_every_ssv_validate_against_the_ssp_schemas(table1):
    from fmpy.ssp import ssd as fmpy_ssd
    from lxml import etree

    _, ssp, _ = table1
    schemas = Path(fmpy_ssd.__file__).parent / "schema"
    ssd_schema = etree.XMLSchema(file=str(schemas / "SystemStructureDescription.xsd"))
    ssv_schema = etree.XMLSchema(file=str(schemas / "SystemStructureParameterValues.xsd"))
    with zipfile.ZipFile(ssp) as zf:
        ssd = etree.fromstring(zf.read("SystemStructure.ssd"))
        ssvs = {n: etree.fromstring(zf.read(n)) for n in zf.namelist() if n.endswith(".ssv")}
    assert ssd_schema.validate(ssd), ssd_schema.error_log
    assert len(ssvs) >= 16
    for name, tree in ssvs.items():
        assert ssv_schema.validate(tree), (name, ssv_schema.error_log)
    # the schemas do find errors: a parameter set without its parameters is refused
    broken = next(iter(ssvs.values()))
    broken.remove(broken[0])
    assert not ssv_schema.validate(broken)
