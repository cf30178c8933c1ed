# Robustness (paper 6.5): "people enter and leave through the doorway while TOMMY was
# monitoring it ... TOMMY never reported a false match - neither when the doorway was empty,
# nor when other people stood in the doorway." TOMMY watches from the east start; a visitor
# walks in through the door and out again and another walks in and stands in the doorway, both
# dressed by the seed (LILY's red and yellow among the colours); a fan in LILY's own colours
# stands in the doorway too, and a bystander comes to stand right beside it and stays while
# LILY arrives. People walk scripted paths and do not make way: LILY sets off once nobody
# stands on her way in (a person standing where she stops would be bumped, and she would take
# that for TOMMY's bump). Any match while LILY is not in the doorway fails the run.
name: lab-people
description: People in any colours walk through and stand in the doorway; LILY arrives too.
scene: cornell_lab
seed: 1
tommy:
  start: tommy-east
  start_spread: 0.15
  heading_spread: 0.3
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]
  start_time: [36.0, 70.0]             # [s] after the people in the door have gone
  speed: [0.18, 0.3]
  stop_spread: 0.08
people:
  - {name: visitor, kind: through-door, door: east-door, start_time: [8.0, 30.0], inside: 1.2,
     outside: 1.6, pause: 1.5, speed: 1.0, clothing: random, height: [1.55, 1.9]}
  - {name: waiter, kind: stop-in-door, door: east-door, start_time: [14.0, 26.0], wait: 6.0,
     depth: -0.5, outside: 1.6, speed: 1.0, clothing: random}
  - {name: fan, kind: stop-in-door, door: east-door, start_time: [5.0, 20.0], wait: 4.0,
     depth: -0.3, outside: 1.6, speed: 0.8, clothing: lily}
  - {name: bystander, kind: walk, path: [[10.8, 7.6], [10.6, 6.95]], start_time: [10.0, 30.0],
     speed: 0.6, clothing: random}       # stays beside the doorway once there
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1
  camera: {sigma: [0.0, 3.0], gain: [0.85, 1.15], bias: [-10.0, 10.0], blur: [0.0, 0.6],
           flicker: 0.02}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
limits: {watch_s: 85.0, sim_s: 230.0, wall_s: 180.0}
expect:
  outcome: detected
  within_s: 1.5
  false_matches: 0
  lily_leaves: true
