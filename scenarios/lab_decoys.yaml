# Things that look like LILY where LILY must not be seen: a copy of her (her shape and colours)
# in the corridor behind the doorway, one in the room right beside the doorway, and a yellow
# drum with a red lid of her size in front of it (off the line of sight: decoys are not on the
# map, so the planner cannot avoid one standing in its view). LILY herself arrives at a time
# the seed draws; TOMMY comes from the west start.
name: lab-decoys
description: Copies of LILY in the corridor and in the room; LILY arrives in the doorway.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-west
  start_spread: 0.15
  heading_spread: 0.3
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]
  start_time: [0.0, 50.0]
  speed: [0.18, 0.3]
  stop_spread: 0.08
decoys:
  - {name: twin-corridor, kind: lily, at: [12.6, 5.7, 3.141592653589793]}
  - {name: twin-room, kind: lily, at: [10.5, 6.95, 3.141592653589793]}
  - {name: drum, kind: block, at: [9.7, 6.75]}
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1
  camera: {sigma: [0.0, 3.0], gain: [0.85, 1.15], bias: [-10.0, 10.0], blur: [0.0, 0.6],
           flicker: 0.02}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
limits: {watch_s: 60.0, sim_s: 200.0, wall_s: 150.0}
expect:
  outcome: detected
  within_s: 1.5
  false_matches: 0
  lily_leaves: true
