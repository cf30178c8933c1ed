# The paper's first start (section 6.5): TOMMY on the west side of the lab, from where the
# doorway cannot be seen. The planner keeps only viewpoints from which the camera can tell LILY
# in the doorway from LILY in the corridor behind it (the recognition range, about 1.3-2.7 m at
# 320 x 240) and that keep TOMMY's wheels clear of the furniture by the position uncertainty:
# the bookshelf is in the way of a straight move, so OMPL plans the path. The seed draws when
# LILY sets off (from as TOMMY sets off to well after it watches), her speed and where she
# stops, TOMMY's exact start, the camera's noise and the light.
name: lab-west
description: TOMMY starts west of the bookshelf; LILY arrives before or while it watches.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-west
  start_spread: 0.15                       # [m] the start is drawn from this disc
  heading_spread: 0.3                      # [rad]
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]   # 1 m beyond the east door, facing into the room
  start_time: [0.0, 50.0]                  # [s] from as TOMMY sets off to after it watches
  speed: [0.18, 0.3]                       # [m/s]
  stop_spread: 0.08                        # [m] along her path
  lateral_spread: 0.1                      # [m] along the door
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1                # [m] the shrink (paper 6.2)
  camera: {sigma: [0.0, 3.0], gain: [0.85, 1.15], bias: [-10.0, 10.0], blur: [0.0, 0.6],
           flicker: 0.02}
  lighting: {ambient: [0.5, 0.7], diffuse: [0.3, 0.5]}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
limits: {watch_s: 60.0, sim_s: 200.0, wall_s: 150.0}
expect:
  outcome: detected
  within_s: 1.5        # [s] after LILY is in the doorway and TOMMY watches
  false_matches: 0
  lily_leaves: true
