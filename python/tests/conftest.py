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


def controller_and_plant(scenario, obstacles=True):
    """The scenario's controller (with its obstacles) and plant at the start, as the scenario
    runner builds them."""
    import pathmpc
    controller = pathmpc.MpcController(scenario.vehicle, scenario.reference_path,
                                       scenario.controller)
    if obstacles:
        controller.set_obstacles(scenario.obstacles)
    plant = pathmpc.Plant(scenario.plant)
    plant.reset(scenario.start_pose, 0.0, scenario.start_speed)
    controller.reset(plant.steering)
    return controller, plant
