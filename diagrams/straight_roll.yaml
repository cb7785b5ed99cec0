# Scenario (b) (paper §3.2, Figs. 5-7): roll by winding in a straight pipe.
#
# The paper's arm stands just before the mouth of a straight pipe (bore radius
# 0.14 m): the mouth is 0.05 m in front of the base, the pipe runs 2.55 m along the
# base's x axis. The base is placed in the world 0.5 m up and turned 90 deg about
# the vertical (so the pipe runs along world +y; this also exercises the world-to-
# base conversion of the pipe).
#
# The tool is held still 1.8 m down the pipe (1.85 m from the base: 0.15 m of slack
# for the arm to wind with), pointing along the pipe axis, while its roll is
# commanded -30 deg -> +30 deg -> -30 deg in 2 deg steps (61 waypoints). Only by
# winding around the bore (the virtual arm of §3.2) can a Hooke-joint chain roll
# its tool; at this depth every roll in +-30 deg is reached inside the bore with
# >= 5 mm clearance and joint changes of about 1 deg per waypoint. Much shallower,
# the slack to absorb is too large; much deeper, too small to wind.
name: straight_roll
arm:
  n_modules: 10
  link_length: 0.2
  link_radius: 0.0275
  joint_limit: 0.7853981633974483   # 45 deg
  X_WB:                              # the base pose in the world
    translation: [0.0, 0.0, 0.5]
    rotation: !Rpy {deg: [0, 0, 90]}
pipe:
  centerline: [[0.0, 0.05, 0.5], [0.0, 2.6, 0.5]]
  radius: 0.14
  blend_radius: 0.0
obstacles: []
targets:
  kind: roll_in_place
  s_start: 1.8
  count: 61
  roll_start: -0.5235987755982988   # -30 deg
  roll_end: 0.5235987755982988      # +30 deg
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
