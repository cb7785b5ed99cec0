# Scenario (a) (paper §5.3-5.4): a curved pipe entered from the open.
#
# The paper's arm (10 modules x 0.2 m, link radius 27.5 mm, +-45 deg joints) stands
# with its base 0.4 m in front of the pipe's mouth (two links in the open), the pipe
# axis along the base's x axis. The pipe runs straight for 0.15 m and then turns
# 90 deg left in the base's x-y plane on an arc of radius 1.0 m (arc from s = 0.15 m
# to s = 1.721 m along the centerline), then runs straight again. Bore radius 0.14 m.
#
# The tool follows the arc of the centerline from s = 1.64 m back to s = 1.48 m
# (60 waypoints, 2.7 mm apart; the tangent turns 9.2 deg), pointing along the
# tangent with constant roll 0 (the base's y axis carried along without twist).
#
# Why these numbers: with its base fixed, the arm can change how deep its tip is in
# the pipe only by the slack its shape can take up (bulging in the open, crossing
# the bend from the outer to the inner wall, winding in the bore). At s = 1.64 m the
# arm lies along the centerline almost taut; below s ~ 1.46 m the slack forces
# joints to their limits. In between every pose is reached inside the bore with
# >= 5 mm clearance, joints <= 22 deg, and joint changes < 1.2 deg per waypoint
#.
name: curved_pipe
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
  centerline: [[0.4, 0.0, 0.0], [1.55, 0.0, 0.0], [1.55, 1.5, 0.0]]
  radius: 0.14
  blend_radius: 1.0
obstacles: []
targets:
  kind: centerline
  s_start: 1.64
  s_end: 1.48
  count: 60
  roll: 0.0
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
  # 4 ms: SAP's implicit joint PD holds each waypoint at least as well as at 1 ms
  # (the demo's tracking) at a quarter of the plant steps; 10 ms needs stiffer gains
  # to settle within each hold, and those stall SAP once the arm is at rest
  time_step: 0.004
  # live output ports (Drake's "output port sampling"): the step stores no reaction
  # forces and contact results for ports nothing reads (a tenth of the step); Meshcat's
  # contact layer computes the contact results when it publishes. The dynamics are the same.
  use_sampled_output_ports: false
  # no geometry here has hydroelastic properties, so the default
  # hydroelastic_with_fallback computes point contact for every pair anyway
  contact_model: point
simulator_config:                    # Drake's SimulatorConfig
  target_realtime_rate: 0.0          # as fast as it goes; 1.0 for wall-clock speed
visualization:                       # Drake's VisualizationConfig (ApplyVisualizationConfig)
  # 25 Hz, the replay's frame rate (one frame per publish): smooth for this slow arm
  # (<= 1 rad/s per joint), and the Meshcat publishers cost a fifth less than at 32 Hz
  publish_period: 0.04
  publish_proximity: true            # the collision capsules and wall boxes, toggled in Meshcat
  # no inertia layer: the arm is a kinematic model whose nominal link masses mean nothing
  # to look at (station.py), and its publisher would cost as much as the triad's
  publish_inertia: false
