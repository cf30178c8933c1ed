# The paper's second start (section 6.5): TOMMY in the south-east, behind the bookshelf that
# hides the doorway. The one-step move takes it to about 2.9 m from the doorway, looking
# north-east; LILY sets off once TOMMY watches and is seen as she arrives.
name: lab-east
description: TOMMY starts south of the east bookshelf; LILY arrives while it watches.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-east
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]
  start_time: 15.0
noise: {odometry_slip: 0.002, position_uncertainty: 0.1}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 1.5, frame_period: 0.2}
limits: {watch_s: 30.0, sim_s: 150.0, wall_s: 120.0}
expect:
  outcome: detected
  planner: one-step
  within_s: 2.0
  false_matches: 0
  lily_leaves: true
