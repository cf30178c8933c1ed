# Robustness (paper 6.5): "people enter and leave through the doorway while TOMMY was
# monitoring it ... TOMMY never reported a false match - neither when the doorway was empty,
# nor when other people stood in the doorway." TOMMY watches from the east start; a visitor
# walks in through the door and out again, another walks in and stands in the doorway for
# 4 s; only then does LILY arrive. Any match before LILY is in the doorway fails the run.
name: lab-people
description: People walk through and stand in the doorway before LILY arrives.
scene: cornell_lab
seed: 1
tommy:
  start: tommy-east
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]
  start_time: 36.0
people:
  - {name: visitor, kind: through-door, door: east-door, start_time: 14.0, inside: 1.2,
     outside: 1.6, pause: 1.5, speed: 1.0}
  - {name: waiter, kind: stop-in-door, door: east-door, start_time: 22.0, wait: 4.0,
     depth: -0.5, outside: 1.6, speed: 1.0}
noise: {odometry_slip: 0.002, position_uncertainty: 0.1}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 1.5, frame_period: 0.2}
limits: {watch_s: 45.0, sim_s: 170.0, wall_s: 150.0}
expect:
  outcome: detected
  planner: one-step
  within_s: 2.0
  false_matches: 0
  lily_leaves: true
