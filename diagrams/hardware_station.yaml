# One scenario file for both worlds: the curved pipe of curved_pipe.yaml with the arm
# welded 0.5 m up and turned 90 deg about z.
#
#   drake-snake run hardware_station          # drake_snake.load_scenario: MakeSnakeStation
#   drake_snake.hardware_station.load_station_scenario(path)
#       = manipulation's LoadScenario(filename=path, scenario_name="station"), with the
#         arm's JointStiffnessDriver gains filled in: MakeHardwareStation, the pipe added
#         by drake_snake.hardware_station.PipeCallback
#
# The station part is manipulation's HardwareStation format; drake_snake reads its arm
# (the add_model of package://drake_snake/..., its base pose from the weld), its other
# directives and plant_config. The drake_snake part is the rest of a drake_snake
# scenario (every field of diagrams/curved_pipe.yaml but arm.X_WB); poses in the world.
station:
  directives:
  - add_model:
      name: snake_arm
      file: package://drake_snake/snake_arm.sdf
  - add_weld:
      parent: world
      child: snake_arm::base
      X_PC:
        translation: [0.0, 0.0, 0.5]
        rotation: !Rpy {deg: [0.0, 0.0, 90.0]}
  model_drivers:
    snake_arm: !JointStiffnessDriver {}   # gains: load_station_scenario fills them
  plant_config:
    time_step: 0.004
    contact_model: point
    discrete_contact_approximation: sap   # JointStiffnessDriver needs SAP
drake_snake:
  pipe:
    # the curved pipe of curved_pipe.yaml, turned and lifted with the base
    centerline: [[0.0, 0.4, 0.5], [0.0, 1.55, 0.5], [-1.5, 1.55, 0.5]]
    radius: 0.14
    blend_radius: 1.0
  targets:
    kind: centerline
    s_start: 1.64
    s_end: 1.48
    count: 60
  controller:
    clearance_margin: 0.005
  visualization:
    publish_period: 0.04
    publish_proximity: true
