# Follow-the-leader insertion on a base feed (beyond the paper).
#
# The paper's arm (10 modules x 0.2 m = 2.0 m, link radius 27.5 mm, +-45 deg joints)
# stands on a linear feed along its base's x axis (feed range 0 to 2.1 m). The pipe's
# mouth is 2.1 m ahead of the base at zero feed, a little more than the arm's length,
# on the feed axis: the feed can bring the base up to the mouth. Bore radius 70 mm.
# The pipe runs straight for 0.6 m, turns 60 deg left (in the base's x-y plane), runs
# 0.7 m, then climbs 50 deg out of that plane, every corner rounded by an arc of
# radius 0.5 m; its centerline is 2.42 m long.
#
# The targets are the tip's depths along the centerline from the mouth: in from
# 0.1 m through both bends to 1.95 m (the base 5 cm short of the mouth), then back
# out, each held for the last 70% of its 1.5 s segment. The controller plans each
# depth by follow-the-leader (every joint point on the path the tip has swept: the
# centerline extended straight back out of the mouth), the joints within 23 deg and
# the body >= 32 mm from the wall; the feed moves at most 0.4 m/s, the joints 1 rad/s.
# The tip's position is commanded (the tool points along its last link, which on a
# bend is off the tangent by up to half a link's turn: the summary's orientation
# error). The replay shows the arm sliding in through both bends and back out.
name: insertion
arm:
  n_modules: 10
  link_length: 0.2
  link_radius: 0.0275
  joint_limit: 0.7853981633974483   # 45 deg
  X_WB:                              # the base at zero feed, in the world
    translation: [0.0, 0.0, 0.0]
    rotation: !Rpy {deg: [0, 0, 0]}
  feed_range: [0.0, 2.1]             # m along the base's x axis
pipe:
  # world frame; the first point is the mouth
  centerline:
    - [2.1, 0.0, 0.0]
    - [2.7, 0.0, 0.0]
    - [3.05, 0.606217782649107, 0.0]
    - [3.435672565811924, 1.2742222617208103, 0.9192533317427736]
  radius: 0.07
  blend_radius: 0.5
obstacles: []
targets:
  kind: insertion
  depths: [0.1, 0.5, 0.9, 1.3, 1.7, 1.95, 1.5, 1.0, 0.5, 0.1]
controller:
  clearance_margin: 0.005
  influence_distance: 0.05
  max_joint_speed: 1.0               # rad/s
  max_feed_speed: 0.4                # m/s
controller_period: 0.01
segment_duration: 1.5
settle_time: 0.5
plant_config:                        # Drake's MultibodyPlantConfig
  # as the curved-pipe demo: 4 ms steps (SAP's implicit joint PD holds the plan as at
  # 1 ms, at a quarter of the steps), ports sampled only when read, point contact
  time_step: 0.002
  use_sampled_output_ports: false
  contact_model: point
simulator_config:                    # Drake's SimulatorConfig
  target_realtime_rate: 0.0          # as fast as it goes; 1.0 for wall-clock speed
visualization:                       # Drake's VisualizationConfig (ApplyVisualizationConfig)
  publish_period: 0.04               # 25 Hz, the replay's frame rate
  publish_proximity: true            # the collision capsules and wall boxes, toggled in Meshcat
  publish_inertia: false             # the kinematic model's nominal masses mean nothing to see
