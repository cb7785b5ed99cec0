"""Shared fixtures: the test arms (paper, 3-module, 25-module) and their Drake plants."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from drake_snake import SnakeArm


def make_test_arms():
    """name -> SnakeArm: the paper's arm and two generalisations that stress the contract."""
    from pydrake.math import RigidTransform, RollPitchYaw

    three = SnakeArm(
        3,
        [0.3, 0.15, 0.25],
        0.03,
        # per-joint, asymmetric limits, so that a swapped joint order would show
        np.radians([-50.0, -30.0, -20.0, -60.0, -45.0, -10.0]),
        np.radians([40.0, 35.0, 70.0, 25.0, 45.0, 80.0]),
    )
    twenty_five = SnakeArm(
        25,
        np.linspace(0.25, 0.1, 25),
        np.linspace(0.04, 0.015, 25),
        np.radians([-60.0, -40.0]),
        np.radians([60.0, 50.0]),
        X_WB=RigidTransform(RollPitchYaw(0.4, -0.3, 1.1), [0.5, -1.0, 2.0]),
    )
    return {"paper": SnakeArm.paper(), "three": three, "twenty_five": twenty_five}


@dataclass
class ArmPlant:
    """An arm added to a finalized MultibodyPlant, with a context to set q in."""

    arm: SnakeArm
    plant: object
    context: object
    instance: object
    tool: object


def build_arm_plant(arm):
    """A continuous MultibodyPlant holding only ``arm``, welded at arm.X_WB."""
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.model import add_arm

    plant = MultibodyPlant(0.0)
    instance = add_arm(plant, arm)
    plant.Finalize()
    return ArmPlant(
        arm=arm,
        plant=plant,
        context=plant.CreateDefaultContext(),
        instance=instance,
        tool=plant.GetFrameByName("tool", instance),
    )


@pytest.fixture(scope="module", params=["paper", "three", "twenty_five"])
def arm_plant(request):
    """Each test arm with its plant, built once per test module."""
    return build_arm_plant(make_test_arms()[request.param])


@pytest.fixture
def rng():
    """A fixed-seed generator, fresh for every test."""
    return np.random.default_rng(20240917)


@pytest.fixture(scope="session")
def sample_arms():
    """The dict of :func:`make_test_arms`."""
    return make_test_arms()


@pytest.fixture(scope="module")
def certified():
    """The certified pipe gauntlet (drake_snake.gauntlet.load_certified)."""
    from drake_snake.gauntlet import CERTIFIED_PATH, load_certified

    if not CERTIFIED_PATH.exists():
        pytest.skip("certified gauntlet data not generated")
    return load_certified()
