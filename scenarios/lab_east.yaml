# The paper's second start (section 6.5): TOMMY in the south-east, behind the bookshelf that
# hides the doorway. A straight move takes it into the recognition range, looking north-east;
# LILY sets off at a time the seed draws, before or while TOMMY watches.
name: lab-east
description: TOMMY starts south of the east bookshelf; LILY arrives before or while it watches.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-east
  start_spread: 0.15
  heading_spread: 0.3
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]
  start_time: [0.0, 40.0]
  speed: [0.18, 0.3]
  stop_spread: 0.08
  lateral_spread: 0.1
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1
  camera: {sigma: [0.0, 3.0], gain: [0.85, 1.15], bias: [-10.0, 10.0], blur: [0.0, 0.6],
           flicker: 0.02}
  lighting: {ambient: [0.5, 0.7], diffuse: [0.3, 0.5]}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
limits: {watch_s: 60.0, sim_s: 200.0, wall_s: 150.0}
expect:
  outcome: detected
  within_s: 1.5
  false_matches: 0
  lily_leaves: true
