# The paper's first start (section 6.5): TOMMY on the west side of the lab, from where the
# doorway cannot be seen. The plan is a one-step move to the west end of the band from which the
# doorway is completely visible (about 9.8 m from it, Figure 16). LILY sets off as TOMMY does,
# so she is in position when TOMMY starts to watch (the paper times the recognition from then:
# "once LILY was in position, the recognition component typically took 2-4 seconds to locate
# LILY"). From that far, head on, LILY in the corridor behind the doorway looks like LILY in it
# (13 % smaller, 12 px wide at 320 x 240, within the matcher's tolerance): a match on her there
# would count as a false match, so she is not made to arrive while TOMMY looks from here.
name: lab-west
description: TOMMY starts west of the bookshelf; LILY enters and waits in the doorway.
scene: cornell_lab
seed: 0
tommy:
  start: tommy-west
goal: doorway
lily:
  start: [12.0, 6.0, 3.141592653589793]   # 1 m beyond the east door, facing into the room
  start_time: 0.0                          # [s] as TOMMY sets off
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1                # [m] the shrink (paper 6.2)
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2}
limits: {watch_s: 20.0, sim_s: 150.0, wall_s: 120.0}
expect:
  outcome: detected
  planner: one-step
  within_s: 2.0        # [s] after LILY is in the doorway and TOMMY watches
  false_matches: 0
  lily_leaves: true
