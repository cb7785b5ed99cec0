# Follow-the-leader insertion on a base feed with the tool's pose held (beyond the paper).
#
# The arm, the feed, the pipe and the depths of insertion.yaml; at every depth the whole
# tool pose is held: along the centerline's tangent, its roll about it that of the
# reference transported along the centerline without twist (targets.mode: pose,
# targets.roll 0), which the arm laid along the bends does not keep by itself. The
# controller plans each depth by follow-the-leader with the last link along the
# tangent (the last joint leaves the path by what the bend requires), the last 4
# modules (6 or all 10 where 4 cannot) re-aimed by SCFABRIK for the roll. A pointed
# last link leaves less room on a bend: the body >= 29.5 mm from the wall (margin 2 mm).
# (A roll off the reference cannot be held in the straight run behind the first bend:
# a Hooke chain rolls its tool only by winding, and the 70 mm bore leaves no room.)
name: insertion_pose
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
  mode: pose
  roll: 0.0                          # rad from the transported reference
  depths: [0.1, 0.5, 0.9, 1.3, 1.7, 1.95, 1.5, 1.0, 0.5, 0.1]
controller:
  clearance_margin: 0.002
  influence_distance: 0.05
  max_joint_speed: 1.0               # rad/s
  max_feed_speed: 0.4                # m/s
controller_period: 0.01
segment_duration: 2.5                # s: the distal re-aims move the joints more per metre of depth
settle_time: 0.5
plant_config:                        # Drake's MultibodyPlantConfig
  # 1 ms (at 2 ms SAP stalls while the rolled arm is held at the deepest depths);
  # ports sampled only when read, point contact
  time_step: 0.001
  use_sampled_output_ports: false
  contact_model: point
simulator_config:                    # Drake's SimulatorConfig
  target_realtime_rate: 0.0          # as fast as it goes; 1.0 for wall-clock speed
visualization:                       # Drake's VisualizationConfig (ApplyVisualizationConfig)
  publish_period: 0.04               # 25 Hz, the replay's frame rate
  publish_proximity: true            # the collision capsules and wall boxes, toggled in Meshcat
  publish_inertia: false             # the kinematic model's nominal masses mean nothing to see
