# An open-plan office that is not the paper's: an L-shaped, non-convex room (an open area to the
# south, a wing running north along the east side), a walled side room in the south-west corner,
# non-convex furniture (L desks, a U-shaped reception counter). From `tommy-side-room` the
# printer bay can be watched only after driving out of the side room and round a corner: no
# one-step motion exists there, so a motion planner is needed.
name: open-plan-office
description: >-
  L-shaped office with a north wing, a walled side room, L-shaped desks and a U-shaped
  reception counter.
boundary: [[0, 0], [14, 0], [14, 12], [10, 12], [10, 6], [0, 6]]
wall_height: 2.7
doors:
  - {name: main-entrance, at: [[7.0, 0], [8.2, 0]]}
  - {name: wing-exit, at: [[14, 9.0], [14, 10.0]]}
obstacles:
  # The side room's partition walls (entrance gap in its east wall, y in [2.6, 3.5]).
  - {name: side-room-north-wall, kind: wall, height: 2.7, polygon: [[0, 3.5], [3.65, 3.5], [3.65, 3.65], [0, 3.65]]}
  - {name: side-room-east-wall, kind: wall, height: 2.7, polygon: [[3.5, 0], [3.65, 0], [3.65, 2.6], [3.5, 2.6]]}
  - {name: side-room-desk, kind: desk, height: 0.75, polygon: [[0.2, 0.2], [1.6, 0.2], [1.6, 0.9], [0.2, 0.9]]}
  - {name: side-room-cabinet, kind: cabinet, height: 1.4, polygon: [[0.2, 2.6], [0.7, 2.6], [0.7, 3.4], [0.2, 3.4]]}
  # Open area: L-shaped desks, a U-shaped reception counter by the entrance, meeting table.
  - {name: desk-l-1, kind: desk, height: 0.75,
     polygon: [[4.6, 4.2], [6.6, 4.2], [6.6, 4.9], [5.3, 4.9], [5.3, 5.6], [4.6, 5.6]]}
  - {name: desk-l-2, kind: desk, height: 0.75,
     polygon: [[7.4, 4.2], [9.2, 4.2], [9.2, 5.6], [8.5, 5.6], [8.5, 4.9], [7.4, 4.9]]}
  - {name: reception, kind: desk, height: 1.1,
     polygon: [[6.3, 1.2], [8.9, 1.2], [8.9, 2.6], [8.4, 2.6], [8.4, 1.7], [6.8, 1.7], [6.8, 2.6], [6.3, 2.6]]}
  - {name: meeting-table, kind: table, height: 0.75, polygon: [[10.8, 1.6], [12.8, 1.6], [12.8, 2.8], [10.8, 2.8]]}
  - {name: chair-m-1, kind: chair, height: 0.9, polygon: [[11.2, 1.0], [11.6, 1.0], [11.6, 1.4], [11.2, 1.4]]}
  - {name: chair-m-2, kind: chair, height: 0.9, polygon: [[12.0, 3.0], [12.4, 3.0], [12.4, 3.4], [12.0, 3.4]]}
  - {name: column, kind: column, height: 2.7, polygon: [[9.6, 2.9], [10.0, 2.9], [10.0, 3.3], [9.6, 3.3]]}
  - {name: plant, kind: other, height: 1.2, polygon: [[13.3, 0.3], [13.7, 0.3], [13.7, 0.7], [13.3, 0.7]]}
  - {name: shelf-south, kind: shelf, height: 1.8, polygon: [[4.2, 0.0], [6.0, 0.0], [6.0, 0.4], [4.2, 0.4]]}
  # North wing: cupboards on the west wall, the printer bay at the north end.
  - {name: cupboard-wing-1, kind: cabinet, height: 2.0, polygon: [[10.0, 7.0], [10.5, 7.0], [10.5, 8.4], [10.0, 8.4]]}
  - {name: cupboard-wing-2, kind: cabinet, height: 2.0, polygon: [[13.4, 6.6], [14.0, 6.6], [14.0, 7.8], [13.4, 7.8]]}
  - {name: sofa-wing, kind: couch, height: 0.8,
     polygon: [[10.0, 9.6], [11.0, 9.6], [11.0, 9.8], [10.2, 9.8], [10.2, 11.0], [11.0, 11.0], [11.0, 11.2], [10.0, 11.2]]}
regions:
  printer-bay: [[11.8, 10.8], [13.2, 10.8], [13.2, 11.7], [11.8, 11.7]]
  entrance: [[7.1, 0.3], [8.1, 0.3], [8.1, 0.9], [7.1, 0.9]]
poses:
  tommy-side-room: [1.6, 1.8, 0.0]
  tommy-lobby: [2.5, 4.8, 0.0]
