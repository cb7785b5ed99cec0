# Scenario (d): free space with an obstacle next to the arm's body (not the tool's path).
#
# The paper's arm (no pipe) reaches 1.93 m straight ahead, nearly its full 2.0 m,
# so its shape is close to the straight line from base to tool; the tool sweeps
# sideways from y = -0.2 m to y = +0.2 m (60 waypoints, 6.8 mm apart) pointing along
# the base's x axis. A bar (box 0.15 x 0.8 x 0.06 m) lies across the arm's line at
# x = 0.95 m, its bottom face 0.01 m above that line: the obstacle-blind solution
# cuts it by about 2 cm at every waypoint (the link radius is 27.5 mm), while
# bowing the body down by a few centimetres (the ~6 cm of slack allow it) clears it
# by >= 5 mm with joint changes below 0.3 deg per waypoint.
# The controller sees the bar through SceneGraph distance queries.
name: obstacle
arm:
  n_modules: 10
  link_length: 0.2
  link_radius: 0.0275
  joint_limit: 0.7853981633974483   # 45 deg
  X_WB:                              # the base pose in the world
    translation: [0.0, 0.0, 0.0]
    rotation: !Rpy {deg: [0, 0, 0]}
pipe: null
obstacles:
  - name: bar
    shape: box
    size: [0.15, 0.8, 0.06]
    X_WO:
      translation: [0.95, 0.0, 0.04]
      rotation: !Rpy {deg: [0, 0, 0]}
targets:
  kind: poses
  # tool poses X_WT in the world frame (Drake's transform schema; no rotation:
  # the tool's x axis along world x)
  poses:
    - {translation: [1.93, -0.200000, 0.0]}
    - {translation: [1.93, -0.193220, 0.0]}
    - {translation: [1.93, -0.186441, 0.0]}
    - {translation: [1.93, -0.179661, 0.0]}
    - {translation: [1.93, -0.172881, 0.0]}
    - {translation: [1.93, -0.166102, 0.0]}
    - {translation: [1.93, -0.159322, 0.0]}
    - {translation: [1.93, -0.152542, 0.0]}
    - {translation: [1.93, -0.145763, 0.0]}
    - {translation: [1.93, -0.138983, 0.0]}
    - {translation: [1.93, -0.132203, 0.0]}
    - {translation: [1.93, -0.125424, 0.0]}
    - {translation: [1.93, -0.118644, 0.0]}
    - {translation: [1.93, -0.111864, 0.0]}
    - {translation: [1.93, -0.105085, 0.0]}
    - {translation: [1.93, -0.098305, 0.0]}
    - {translation: [1.93, -0.091525, 0.0]}
    - {translation: [1.93, -0.084746, 0.0]}
    - {translation: [1.93, -0.077966, 0.0]}
    - {translation: [1.93, -0.071186, 0.0]}
    - {translation: [1.93, -0.064407, 0.0]}
    - {translation: [1.93, -0.057627, 0.0]}
    - {translation: [1.93, -0.050847, 0.0]}
    - {translation: [1.93, -0.044068, 0.0]}
    - {translation: [1.93, -0.037288, 0.0]}
    - {translation: [1.93, -0.030508, 0.0]}
    - {translation: [1.93, -0.023729, 0.0]}
    - {translation: [1.93, -0.016949, 0.0]}
    - {translation: [1.93, -0.010169, 0.0]}
    - {translation: [1.93, -0.003390, 0.0]}
    - {translation: [1.93, 0.003390, 0.0]}
    - {translation: [1.93, 0.010169, 0.0]}
    - {translation: [1.93, 0.016949, 0.0]}
    - {translation: [1.93, 0.023729, 0.0]}
    - {translation: [1.93, 0.030508, 0.0]}
    - {translation: [1.93, 0.037288, 0.0]}
    - {translation: [1.93, 0.044068, 0.0]}
    - {translation: [1.93, 0.050847, 0.0]}
    - {translation: [1.93, 0.057627, 0.0]}
    - {translation: [1.93, 0.064407, 0.0]}
    - {translation: [1.93, 0.071186, 0.0]}
    - {translation: [1.93, 0.077966, 0.0]}
    - {translation: [1.93, 0.084746, 0.0]}
    - {translation: [1.93, 0.091525, 0.0]}
    - {translation: [1.93, 0.098305, 0.0]}
    - {translation: [1.93, 0.105085, 0.0]}
    - {translation: [1.93, 0.111864, 0.0]}
    - {translation: [1.93, 0.118644, 0.0]}
    - {translation: [1.93, 0.125424, 0.0]}
    - {translation: [1.93, 0.132203, 0.0]}
    - {translation: [1.93, 0.138983, 0.0]}
    - {translation: [1.93, 0.145763, 0.0]}
    - {translation: [1.93, 0.152542, 0.0]}
    - {translation: [1.93, 0.159322, 0.0]}
    - {translation: [1.93, 0.166102, 0.0]}
    - {translation: [1.93, 0.172881, 0.0]}
    - {translation: [1.93, 0.179661, 0.0]}
    - {translation: [1.93, 0.186441, 0.0]}
    - {translation: [1.93, 0.193220, 0.0]}
    - {translation: [1.93, 0.200000, 0.0]}
controller:
  method: scfabrik
  mode: pose
  tol_position: 1.0e-5
  tol_orientation: 1.7453292519943296e-4
  max_iterations: 400
  clearance_margin: 0.005
  influence_distance: 0.05
  use_q_measured: false
  use_pipe: true
controller_period: 0.01
segment_duration: 0.1
settle_time: 0.5
plant_config:                        # Drake's MultibodyPlantConfig
  time_step: 0.001
simulator_config:                    # Drake's SimulatorConfig
  target_realtime_rate: 0.0          # as fast as it goes; 1.0 for wall-clock speed
visualization:                       # Drake's VisualizationConfig (ApplyVisualizationConfig)
  publish_period: 0.03125            # 32 Hz, the replay's frame rate
  publish_proximity: true            # the collision capsules and wall boxes, toggled in Meshcat
