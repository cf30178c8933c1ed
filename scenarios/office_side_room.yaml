# Beyond the paper's one-step motion: in the open-plan office TOMMY starts inside the walled
# side room, and no point from which the entrance can be seen completely (and LILY in it
# recognized) is reachable by a turn and one straight move. OMPL plans the way out through the
# side room's door; LILY then comes in through the main entrance from the south, at a time the
# seed draws.
name: office-side-room
description: TOMMY needs an OMPL path out of the side room to watch the entrance.
scene: office
seed: 0
tommy:
  start: tommy-side-room
goal: entrance
lily:
  start_time: [0.0, 50.0]  # start: 1 m beyond the door nearest the entrance, facing in
  enter: 1.4               # [m] she stops 0.4 m inside, leaving room in front of her to the
                           # reception counter for TOMMY (her bumper is on her front and back)
  speed: [0.18, 0.3]
  stop_spread: 0.05
noise:
  odometry_slip: 0.002
  position_uncertainty: 0.1
  camera: {sigma: [0.0, 3.0], gain: [0.85, 1.15], bias: [-10.0, 10.0], blur: [0.0, 0.6],
           flicker: 0.02}
planner: {robot_radius: 0.23, spacing: 0.1, time_limit: 5.0}
# 480 x 360, not the lab's 320 x 240: the reception counter leaves no viewpoint within the
# 320 x 240 camera's recognition range (2.7 m) of the entrance; at 480 x 360 it is 3.2 m.
vision: {model_distance: 4.0, fraction: 0.8, threshold: 2.0, frame_period: 0.2,
         camera: {width: 480, height: 360}}
limits: {watch_s: 80.0, sim_s: 240.0, wall_s: 180.0}
expect:
  outcome: detected
  planner: ompl
  within_s: 1.5
  false_matches: 0
  lily_leaves: true
