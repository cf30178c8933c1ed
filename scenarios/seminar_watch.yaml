# A map the paper did not have: TOMMY at the front of a seminar room watches the door at the
# back, with rows of tables between; LILY comes in at a time the seed draws, before or while
# TOMMY watches.
name: seminar-watch
description: TOMMY watches a seminar room's door from the front; LILY comes in.
scene: seminar
seed: 0
tommy:
  start: tommy-front
  start_spread: 0.15
  heading_spread: 0.3
goal: doorway
lily:
  start_time: [0.0, 50.0]        # start: 1 m beyond the door, facing in
  speed: [0.18, 0.3]
  stop_spread: 0.05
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
