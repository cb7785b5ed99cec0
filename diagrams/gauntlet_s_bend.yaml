# Gauntlet pipe 036_s_bend (an S-bend) of drake_snake.gauntlet.generate() (its default
# seed and count) as a closed-loop scenario: the pipe as generated, in the base frame
# (base at the world origin), bore radius 124.5 mm, corners rounded by arcs of
# radius 0.923 m.
#
# The tool follows the centerline from s = 1.0968 m to s = 1.1118 m (4 waypoints,
# 5.0 mm apart, pointing along the tangent, constant roll
# -12.90 deg): the longest run of consecutive waypoints of this pipe's pose
# path that an independent Drake IK + SNOPT certified clear of the bore by 5 mm
# (drake_snake/data/gauntlet.npz, benchmarks/gauntlet_certify.py).
name: gauntlet_s_bend
arm:
  n_modules: 10
  link_length: 0.2
  link_radius: 0.0275
  joint_limit: 0.7853981633974483   # 45 deg
  X_WB:                              # the base pose in the world
    translation: [0.0, 0.0, 0.0]
    rotation: !Rpy {deg: [0, 0, 0]}
pipe:
  # world frame; the first point is the mouth (the entry plane passes through it)
  centerline: [
    [0.707950501, -0.385362886, 0.200935816],
    [1.206725152, -0.81671129, 0.342959501],
    [1.327539127, -1.594557184, 0.238235887],
    [2.347399897, -2.476549311, 0.528636341]]
  radius: 0.124479794723
  blend_radius: 0.923000584079
obstacles: []
targets:
  kind: centerline
  s_start: 1.09678414129
  s_end: 1.11178414129
  count: 4
  roll: -0.225071981816
controller:
  method: scfabrik
  mode: pose
  tol_position: 1.0e-5
  tol_orientation: 1.7453292519943296e-4   # 0.01 deg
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
