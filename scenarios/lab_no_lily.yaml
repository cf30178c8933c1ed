# LILY never comes: TOMMY watches the doorway for the whole watch time while people in any
# colours (one in LILY's own) walk through and stand in it, and two copies of LILY stand where
# they must not be taken for her: in the corridor behind the door and in the room beside the
# doorway. It must neither report a match nor hang; the outcome is not_detected.
name: lab-no-lily
description: People and copies of LILY near the doorway; LILY never comes.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-east
  start_spread: 0.15
  heading_spread: 0.3
goal: doorway
lily: null
people:
  - {name: visitor, kind: through-door, door: east-door, start_time: [2.0, 15.0], inside: 1.2,
     clothing: random}
  - {name: fan, kind: stop-in-door, door: east-door, start_time: [5.0, 20.0], wait: 6.0,
     depth: -0.5, clothing: lily}
decoys:
  - {name: twin-corridor, kind: lily, at: [12.3, 6.0, 3.141592653589793]}
  - {name: twin-room, kind: lily, at: [9.7, 6.0, 3.141592653589793]}
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1
  camera: {sigma: [0.0, 3.0], gain: [0.85, 1.15], bias: [-10.0, 10.0], blur: [0.0, 0.6],
           flicker: 0.02}
vision: {frame_period: 0.2, threshold: 2.0}
limits: {watch_s: 30.0, sim_s: 120.0, wall_s: 120.0}
expect:
  outcome: not_detected
  false_matches: 0
