"""FMUs for the interoperability tests, built once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def controller_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, dict[str, Path]]:
    """The controller FMUs, FMI 2.0 and FMI 3.0: ``{2: {"LeaderStateFeedback": ...}, 3: ...}``."""
    from cosim_formation.export import build_fmus
    from cosim_formation.export.build import CONTROLLERS_PACKAGE

    return {version: build_fmus(out_dir=tmp_path_factory.mktemp(f"controllers{version}"),
                                modelica_dir=REPO / "modelica", fmi_version=version,
                                package=CONTROLLERS_PACKAGE)
            for version in (2, 3)}


@pytest.fixture(scope="session")
def paper_designs():
    """The paper's leader (2 kg) and follower (0.64 kg) designs."""
    from cosim_formation.control import design_follower, design_leader, linear_model
    from cosim_formation.control.paper import (
        PAPER_FOLLOWER_MASS,
        PAPER_G,
        PAPER_LEADER_MASS,
        PAPER_Q,
        PAPER_R,
    )

    leader = design_leader(linear_model(mass=PAPER_LEADER_MASS, g=PAPER_G))
    follower = design_follower(linear_model(mass=PAPER_FOLLOWER_MASS, g=PAPER_G), leader,
                               Q=PAPER_Q, R=PAPER_R)
    return leader, follower


@pytest.fixture(scope="session")
def package_fmus(modelica_fmus):
    """The FMUs of packages, one per parameterisation, shared by the session's packages.

    Built from the repository's Modelica library and kept in the session's cache folder,
    so a package that reuses a plant's or a controller's values builds nothing again.
    """
    from cosim_formation.ssp.fmus import PackageFmus

    fmus = PackageFmus(modelica=modelica_fmus)
    yield fmus
    fmus.blocks.close()
