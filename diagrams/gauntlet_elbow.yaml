# Gauntlet pipe 005_elbow (a snug elbow) of drake_snake.gauntlet.generate() (its default
# seed and count) as a closed-loop scenario: the pipe as generated, in the base frame
# (base at the world origin), bore radius 108.4 mm, corners rounded by arcs of
# radius 0.865 m.
#
# The tool follows the centerline from s = 1.0539 m to s = 1.0939 m (9 waypoints,
# 5.0 mm apart, pointing along the tangent, constant roll
# 1.52 deg): the longest run of consecutive waypoints of this pipe's pose
# path that an independent Drake IK + SNOPT certified clear of the bore by 5 mm
# (drake_snake/data/gauntlet.npz, benchmarks/gauntlet_certify.py).
name: gauntlet_elbow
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
    [0.779207955, -0.301567332, 0.282848205],
    [1.422643423, -0.719321099, 0.581382984],
    [2.28698777, 0.312763667, 1.510518455]]
  radius: 0.108354733384
  blend_radius: 0.865223094851
obstacles: []
targets:
  kind: centerline
  s_start: 1.053947862456
  s_end: 1.093947862456
  count: 9
  roll: 0.026522382259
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
