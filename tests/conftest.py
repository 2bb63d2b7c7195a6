"""Fixtures shared by the whole suite."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MODELICA_DIR = REPO / "modelica"


@pytest.fixture(scope="session", autouse=True)
def own_cache_dir(tmp_path_factory: pytest.TempPathFactory):
    """The test session's own cache folder: tests never read or fill the user's cache.

    Set in the environment, so the command-line tests' subprocesses use it too.
    """
    from cosim_formation.cachedir import ENV

    with pytest.MonkeyPatch.context() as patch:
        path = tmp_path_factory.mktemp("cache")
        patch.setenv(ENV, str(path))
        yield path


@pytest.fixture(scope="session")
def plant_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Our plant FMUs, built once per test session from ``modelica/``.

    Returns
    -------
    dict of str to Path
        ``{"LinearHover": .../LinearHover.fmu, "Nonlinear": .../Nonlinear.fmu, ...}``
    """
    from cosim_formation.export import build_fmus

    out = tmp_path_factory.mktemp("fmus")
    return build_fmus(out_dir=out, modelica_dir=MODELICA_DIR)


@pytest.fixture(scope="session")
def modelica_fmus():
    """Builds the Modelica library's models with given defaults, kept in the session's cache.

    One per session: the library is parsed and each model flattened once.
    """
    from cosim_formation.export.modelica_fmus import ModelicaFmus

    fmus = ModelicaFmus(MODELICA_DIR)
    yield fmus
    fmus.close()


@pytest.fixture(scope="session")
def fmi3_plant_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """FMI 3.0 FMUs of the two paper plants, built once per test session.

    Returns
    -------
    dict of str to Path
        ``{"LinearHover": ..., "Nonlinear": ...}``
    """
    from cosim_formation.export import build_fmus

    out = tmp_path_factory.mktemp("fmi3_plants")
    return build_fmus(out_dir=out, models=["LinearHover", "Nonlinear"],
                      modelica_dir=MODELICA_DIR, fmi_version=3)


@pytest.fixture(scope="session")
def mixer_fmu(tmp_path_factory: pytest.TempPathFactory):
    """The motor mixer FMU of an FMI version (2 or 3), built on first use once per session.

    Returns
    -------
    callable
        ``mixer_fmu(version) -> Path``.
    """
    from cosim_formation.blocks.mixer import mixer_spec
    from cosim_formation.export.block_fmu import build_block_fmu

    out = tmp_path_factory.mktemp("mixer_fmus")
    built: dict[int, Path] = {}

    def get(version: int) -> Path:
        if version not in built:
            built[version] = build_block_fmu(mixer_spec(), out / f"MotorMixer{version}.fmu",
                                             fmi_version=version)
        return built[version]

    return get


@pytest.fixture(scope="session")
def prediction_fmu(tmp_path_factory: pytest.TempPathFactory):
    """The prediction FMU of a layout and FMI version, built on first use once per session.

    Returns
    -------
    callable
        ``prediction_fmu(layout, version) -> Path`` (layout: a ``PredictionLayout``).
    """
    from cosim_formation.blocks.prediction import prediction_spec
    from cosim_formation.export.block_fmu import build_block_fmu

    out = tmp_path_factory.mktemp("prediction_fmus")
    built: dict[tuple[object, int], Path] = {}

    def get(layout, version: int) -> Path:
        if (layout, version) not in built:
            built[layout, version] = build_block_fmu(
                prediction_spec(layout), out / f"prediction{len(built)}.fmu",
                fmi_version=version)
        return built[layout, version]

    return get
