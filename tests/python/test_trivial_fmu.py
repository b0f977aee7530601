"""The trivial FMU (fmus/trivial): valid, and simulates in every interface it declares."""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import fmu_files

MODEL_IDENTIFIER = "Trivial"


@pytest.fixture(scope="module")
def fmu(fmu_path):
    return str(fmu_path(MODEL_IDENTIFIER))


@pytest.fixture(scope="module")
def md(fmu):
    return read_model_description(fmu)


def test_validates_without_problems(fmu):
    problems = validate_fmu(fmu)
    assert problems == [], "\n".join(problems)


def test_archive_layout(fmu, md):
    files = fmu_files(fmu)
    assert files[0] == "modelDescription.xml"
    assert f"binaries/linux64/{MODEL_IDENTIFIER}.so" in files
    assert "documentation/index.html" in files
    assert md.fmiVersion == "2.0"
    assert md.guid.startswith("{") and md.guid.endswith("}")


def _check_result(md, result):
    experiment = md.defaultExperiment
    assert len(result) >= 2
    assert result["time"][0] == pytest.approx(float(experiment.startTime or 0.0))
    assert result["time"][-1] == pytest.approx(float(experiment.stopTime))
    for name in result.dtype.names:
        if np.issubdtype(result[name].dtype, np.floating):
            assert np.all(np.isfinite(result[name])), f"{name} is not finite"


def test_simulates_in_co_simulation(fmu, md):
    assert md.coSimulation is not None, "the trivial FMU must support Co-Simulation"
    result = simulate_fmu(fmu, fmi_type="CoSimulation")
    _check_result(md, result)


def test_simulates_in_model_exchange(fmu, md):
    if md.modelExchange is None:
        pytest.fail("the FMU declares no ModelExchange; drop this test if that is intended")
    result = simulate_fmu(fmu, fmi_type="ModelExchange")
    _check_result(md, result)
    # the same experiment in CS and ME ends at (about) the same outputs
    if md.coSimulation is not None:
        cs = simulate_fmu(fmu, fmi_type="CoSimulation")
        for v in md.modelVariables:
            if v.causality == "output" and v.type == "Real":
                a, b = float(cs[v.name][-1]), float(result[v.name][-1])
                assert math.isclose(a, b, rel_tol=1e-2, abs_tol=1e-6), (v.name, a, b)
