# Scenario (c): an S-bend, the tool following the centerline.
#
# The paper's arm stands 0.3 m in front of the pipe's mouth (bore radius 0.14 m).
# The pipe runs 0.85 m along the base's x axis, climbs 30 deg, levels off again
# (corners rounded by arcs of radius 1.0 m: s = 0.582-1.106 m and 1.170-1.693 m),
# and so offsets the bore by 0.3 m in the vertical x-z plane, then runs straight.
#
# The tool follows the centerline from s = 1.55 m (on the second arc) to s = 1.69 m
# (the end of that arc), 60 waypoints 2.4 mm apart, pointing along the tangent with roll 0
# (for a curve in the base's x-z plane that is the frame of a pitch-only arm), while
# the body passes through both bends. As in curved_pipe.yaml, the fixed base lets
# the tip's depth change only by the slack the shape can absorb, so the range sits
# near the deepest reach (s ~ 1.72 m). Every waypoint is reached inside the bore
# with >= 5 mm clearance and joint changes below 1 deg per waypoint.
name: s_bend
arm:
  n_modules: 10
  link_length: 0.2
  link_radius: 0.0275
  joint_limit: 0.7853981633974483   # 45 deg
  X_WB:                              # the base pose in the world
    translation: [0.0, 0.0, 0.0]
    rotation: !Rpy {deg: [0, 0, 0]}
pipe:
  centerline: [[0.3, 0.0, 0.0], [1.15, 0.0, 0.0], [1.669615, 0.0, 0.3], [2.469615, 0.0, 0.3]]
  radius: 0.14
  blend_radius: 1.0
obstacles: []
targets:
  kind: centerline
  s_start: 1.55
  s_end: 1.69
  count: 60
  roll: 0.0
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
