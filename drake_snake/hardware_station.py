"""The arm in manipulation's HardwareStation (paper §5.3-5.4 on a Drake user's station),
from the same scenario file that :func:`drake_snake.scenario.load_scenario` reads.

Such a file holds one HardwareStation scenario (manipulation's ``LoadScenario`` format)
and, beside it, this package's part under ``drake_snake:`` (the pipe, obstacles,
targets and controller; see :mod:`drake_snake.scenario`)::

    station:                    # LoadScenario(filename=..., scenario_name="station")
      directives:
      - add_model: {name: snake_arm, file: package://drake_snake/snake_arm.sdf}
      - add_weld: {parent: world, child: snake_arm::base}
      model_drivers:
        snake_arm: !JointStiffnessDriver {}   # gains filled by load_station_scenario
    drake_snake:                # load_scenario(...): the rest of the run
      pipe: {centerline: [[0.4, 0, 0], [1.55, 0, 0]], radius: 0.14}

:func:`load_station_scenario` loads the station part with manipulation's
``LoadScenario`` and gives the arm's ``JointStiffnessDriver`` the joint gains that
:func:`joint_stiffness_gains` computes; :class:`PipeCallback` is the
``parser_prefinalize_callback`` of ``MakeHardwareStation`` that adds the pipe wall and
the obstacles of the ``drake_snake`` part. Requires ``pip install manipulation``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from drake_snake.scenario import Scenario, load_scenario, station_file_parts

__all__ = ["PipeCallback", "joint_stiffness_gains", "load_station_scenario"]


def _manipulation_station() -> Any:
    try:
        import manipulation.station as station
    except ImportError as exc:
        raise ImportError(
            "drake_snake.hardware_station needs manipulation (pip install manipulation)"
        ) from exc
    return station


def joint_stiffness_gains(
    plant: Any,
    model_instance: Any,
    bandwidth: float | None = None,
    damping: float | None = None,
    plant_context: Any = None,
) -> dict[str, Any]:
    """{actuator name: manipulation's ``JointPdControllerGains``} for a
    ``JointStiffnessDriver`` of the arm ``model_instance`` of ``plant``: the joint PD
    gains that :func:`drake_snake.MakeSnakeStation` uses (:func:`drake_snake.station.pd_gains`,
    at ``plant_context``, by default the plant's default context)."""
    from drake_snake.station import PD_BANDWIDTH, PD_DAMPING, pd_gains

    station = _manipulation_station()
    context = plant.CreateDefaultContext() if plant_context is None else plant_context
    kp, kd = pd_gains(
        plant,
        context,
        model_instance,
        PD_BANDWIDTH if bandwidth is None else bandwidth,
        PD_DAMPING if damping is None else damping,
    )
    names = [
        plant.get_joint_actuator(a).name() for a in plant.GetJointActuatorIndices(model_instance)
    ]
    return {
        n: station.JointPdControllerGains(kp=float(p), kd=float(d))
        for n, p, d in zip(names, kp, kd, strict=True)
    }


def _arm_plant(scenario: Scenario) -> tuple[Any, Any]:
    """A finalized MultibodyPlant of the scenario's arm alone, and its instance."""
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.model import add_arm

    plant = MultibodyPlant(0.001)
    from drake_snake.scenario import _snake_arm

    instance = add_arm(plant, _snake_arm(scenario, "the HardwareStation recipe"))
    plant.Finalize()
    return plant, instance


def load_station_scenario(path: str | Path) -> Any:
    """manipulation's ``Scenario`` of the HardwareStation part of a shared scenario file
    (``LoadScenario(filename=path, scenario_name=<its key>)``), with every
    ``JointStiffnessDriver`` of the arm that names no gains given
    :func:`joint_stiffness_gains`; ValueError when the file is not a shared one."""
    from pydrake.common.yaml import yaml_load

    station = _manipulation_station()
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"scenario file {str(path)!r} does not exist")
    key, _, _ = station_file_parts(yaml_load(filename=str(path)))
    snake = load_scenario(path)  # checks the file as a whole
    hw = station.LoadScenario(filename=str(path), scenario_name=key)
    arm_names = [
        d.add_model.name
        for d in hw.directives
        if d.add_model is not None and d.add_model.file.startswith("package://drake_snake/")
    ]
    for name in arm_names:
        driver = hw.model_drivers.get(name)
        if isinstance(driver, station.JointStiffnessDriver) and not driver.gains:
            plant, instance = _arm_plant(snake)
            driver.gains = joint_stiffness_gains(plant, instance)
    return hw


class PipeCallback:
    """``MakeHardwareStation(..., parser_prefinalize_callback=PipeCallback(scenario))``:
    registers the pipe wall (the fine pieces of :func:`drake_snake.scene.add_pipe`, in
    the world at the scenario's ``arm.X_WB``) and the obstacles on the station's plant
    before it is finalized. After the call, :attr:`pipe_geometry_ids` are the wall's
    collision geometries (for ``ScfabrikController(..., pipe_geometry_ids=...)``) and
    :attr:`obstacle_geometry_ids` the obstacles'."""

    def __init__(self, scenario: Scenario) -> None:
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario must be a Scenario, got {type(scenario).__name__}")
        self._scenario = scenario
        self.pipe_geometry_ids: tuple[Any, ...] = ()
        self.obstacle_geometry_ids: tuple[Any, ...] = ()

    def __call__(self, parser: Any) -> None:
        from drake_snake.scene import add_obstacle, add_pipe

        plant = parser.plant()
        pipe = self._scenario.make_pipe()
        X_WB = np.asarray(self._scenario.arm.base_pose(), dtype=float)
        if pipe is not None:
            self.pipe_geometry_ids = tuple(add_pipe(plant, pipe, X_WB))
        self.obstacle_geometry_ids = tuple(add_obstacle(plant, o) for o in self._scenario.obstacles)
