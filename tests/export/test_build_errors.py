"""Bad Modelica input: a clear error naming model, file and line; no half-written FMU."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from cosim_formation import cli

#: these tests build FMUs of their own (several seconds each)
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]

UNSUPPORTED = """within QuadcopterFormation.Plants;
model Broken "A plant with an algorithm section, which the front end does not translate"
  extends QuadcopterFormation.Interfaces.PartialQuadcopter;
  Real a(unit="m/s2") "Vertical acceleration";
equation
  der(x) = vx; der(vx) = 0; der(y) = vy; der(vy) = 0; der(z) = vz; der(vz) = a;
  der(psi) = dpsi; der(dpsi) = u2; der(theta) = dtheta; der(dtheta) = u3;
  der(phi) = dphi; der(dphi) = u4;
algorithm
  a := u1/m;
end Broken;
"""


@pytest.fixture()
def library(tmp_path):
    """A copy of the Modelica package and an output folder with both FMUs built from it."""
    modelica = tmp_path / "modelica"
    shutil.copytree(REPO / "modelica", modelica)
    out = tmp_path / "fmus"
    assert cli.main(["build-fmus", "--out", str(out), "--modelica", str(modelica)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    return modelica, out, before


def assert_untouched(out, before):
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_syntax_error_names_file_and_line_and_writes_nothing(library, capsys):
    modelica, out, before = library
    source = modelica / "QuadcopterFormation" / "Plants" / "Nonlinear.mo"
    lines = source.read_text().splitlines()
    number = next(i for i, text in enumerate(lines, 1) if "der(vz) =" in text)
    lines[number - 1] = "  der(vz) = thrust_acc*cos(theta)*cos(phi) - g +;"
    source.write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    status = cli.main(["build-fmus", "--out", str(out), "--modelica", str(modelica)])
    err = capsys.readouterr().err
    assert status == 2
    assert "Nonlinear.mo" in err and f"line {number}" in err and "syntax error" in err
    assert "Traceback" not in err
    assert_untouched(out, before)


def test_unsupported_construct_names_model_file_and_line(library, capsys):
    modelica, out, before = library
    plants = modelica / "QuadcopterFormation" / "Plants"
    (plants / "Broken.mo").write_text(UNSUPPORTED)
    (plants / "package.order").write_text((plants / "package.order").read_text() + "Broken\n")
    capsys.readouterr()
    status = cli.main(["build-fmus", "--out", str(out), "--modelica", str(modelica),
                       "--model", "Broken"])
    err = capsys.readouterr().err
    assert status == 2
    assert "QuadcopterFormation.Plants.Broken" in err and "Broken.mo" in err
    assert "line 9" in err  # the algorithm section
    assert_untouched(out, before)


def test_a_failing_model_leaves_the_others_written(library, capsys):
    modelica, out, before = library
    plants = modelica / "QuadcopterFormation" / "Plants"
    (plants / "Broken.mo").write_text(UNSUPPORTED)
    (plants / "package.order").write_text((plants / "package.order").read_text() + "Broken\n")
    for path in out.glob("*.fmu"):
        path.unlink()
    assert cli.main(["build-fmus", "--out", str(out), "--modelica", str(modelica)]) == 2
    assert sorted(p.name for p in out.iterdir()) == sorted(before)
    assert {p.name: p.read_bytes() for p in out.glob("*.fmu")} == {
        k: v for k, v in before.items() if k.endswith(".fmu")}


def test_unknown_model_lists_the_models(library, capsys):
    modelica, out, before = library
    capsys.readouterr()
    assert cli.main(["build-fmus", "--out", str(out), "--modelica", str(modelica),
                     "--model", "Nonlinaer"]) == 2
    err = capsys.readouterr().err
    assert "Nonlinaer" in err and "LinearHover" in err and "Nonlinear" in err
    assert_untouched(out, before)
