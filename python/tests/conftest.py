"""Shared fixtures of the pathmpc binding tests (run by ctest python:pytest, which sets the
environment: PYTHONPATH to the built package, the tools' and the reference program's paths)."""

import os
import pathlib

import pytest


def _env_path(name):
    value = os.environ.get(name)
    if not value:
        pytest.skip(f"{name} is not set (run the tests through ctest)")
    return pathlib.Path(value)


@pytest.fixture(scope="session")
def source_dir():
    return _env_path("PATHMPC_SOURCE_DIR")


@pytest.fixture(scope="session")
def scenarios(source_dir):
    return source_dir / "examples" / "scenarios"


@pytest.fixture(scope="session")
def sim_exe():
    return _env_path("PATHMPC_SIM")


@pytest.fixture(scope="session")
def step_reference_exe():
    return _env_path("PATHMPC_STEP_REFERENCE")
