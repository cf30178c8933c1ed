# LILY never comes: TOMMY watches the empty doorway for the whole watch time and must neither
# report a match nor hang; the outcome is not_detected.
name: lab-no-lily
description: TOMMY watches an empty doorway until its time limit.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-east
goal: doorway
lily: null
noise: {odometry_slip: 0.002, position_uncertainty: 0.1}
vision: {frame_period: 0.2, threshold: 1.5}
limits: {watch_s: 12.0, sim_s: 90.0, wall_s: 90.0}
expect:
  outcome: not_detected
  planner: one-step
  false_matches: 0
