# Beyond the paper's one-step motion: in the open-plan office TOMMY starts inside the walled
# side room, and no point from which the entrance can be seen completely is reachable by a
# turn and one straight move. OMPL plans the way out through the side room's door; LILY then
# comes in through the main entrance from the south.
name: office-side-room
description: TOMMY needs an OMPL path out of the side room to watch the entrance.
scene: office
seed: 0
tommy:
  start: tommy-side-room
goal: entrance
lily:
  start_time: 0.0        # start: 1 m beyond the door nearest the entrance, facing in
  enter: 1.4             # [m] she stops 0.4 m inside, leaving room in front of her to the
                         # reception counter for TOMMY (her bumper is on her front and back)
noise: {odometry_slip: 0.002, position_uncertainty: 0.1}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
vision: {model_distance: 4.0, fraction: 0.8, threshold: 1.5, frame_period: 0.2}
limits: {watch_s: 30.0, sim_s: 180.0, wall_s: 150.0}
expect:
  outcome: detected
  planner: ompl
  within_s: 2.0
  false_matches: 0
  lily_leaves: true
