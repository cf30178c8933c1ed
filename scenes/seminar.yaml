# A seminar room (not in the paper): rows of tables facing a lectern, the door in the north
# wall near its east end. TOMMY starts at the front by the lectern, from where the tables and
# the shelf hide the doorway; LILY comes in through the door and stops just inside it.
name: seminar-room
description: >-
  A 9 x 7 m seminar room: three rows of tables with chairs, a lectern, a shelf and a cabinet;
  the door in the north wall.
boundary: [[0, 0], [9, 0], [9, 7], [0, 7]]
wall_height: 2.6
doors:
  - {name: north-door, at: [[6.4, 7], [7.4, 7]]}
obstacles:
  # Three rows of two tables each, chairs behind them (to the north).
  - {name: table-1a, kind: table, height: 0.75, polygon: [[1.0, 2.0], [3.4, 2.0], [3.4, 2.6], [1.0, 2.6]]}
  - {name: table-1b, kind: table, height: 0.75, polygon: [[4.0, 2.0], [6.4, 2.0], [6.4, 2.6], [4.0, 2.6]]}
  - {name: table-2a, kind: table, height: 0.75, polygon: [[1.0, 3.6], [3.4, 3.6], [3.4, 4.2], [1.0, 4.2]]}
  - {name: table-2b, kind: table, height: 0.75, polygon: [[4.0, 3.6], [6.4, 3.6], [6.4, 4.2], [4.0, 4.2]]}
  - {name: table-3a, kind: table, height: 0.75, polygon: [[1.0, 5.2], [3.4, 5.2], [3.4, 5.8], [1.0, 5.8]]}
  - {name: table-3b, kind: table, height: 0.75, polygon: [[4.0, 5.2], [6.4, 5.2], [6.4, 5.8], [4.0, 5.8]]}
  - {name: chair-1, kind: chair, height: 0.9, polygon: [[2.0, 2.75], [2.4, 2.75], [2.4, 3.15], [2.0, 3.15]]}
  - {name: chair-2, kind: chair, height: 0.9, polygon: [[5.0, 2.75], [5.4, 2.75], [5.4, 3.15], [5.0, 3.15]]}
  - {name: chair-3, kind: chair, height: 0.9, polygon: [[2.0, 4.35], [2.4, 4.35], [2.4, 4.75], [2.0, 4.75]]}
  - {name: chair-4, kind: chair, height: 0.9, polygon: [[5.0, 4.35], [5.4, 4.35], [5.4, 4.75], [5.0, 4.75]]}
  - {name: chair-5, kind: chair, height: 0.9, polygon: [[2.0, 5.95], [2.4, 5.95], [2.4, 6.35], [2.0, 6.35]]}
  # The lectern at the front, a shelf standing out from the east wall, a cabinet in the corner.
  - {name: lectern, kind: desk, height: 1.1, polygon: [[3.6, 0.4], [5.0, 0.4], [5.0, 1.0], [3.6, 1.0]]}
  - {name: shelf-east, kind: bookshelf, height: 1.9, polygon: [[7.2, 3.0], [9.0, 3.0], [9.0, 3.4], [7.2, 3.4]]}
  - {name: cabinet-ne, kind: cabinet, height: 1.3, polygon: [[8.3, 6.2], [9.0, 6.2], [9.0, 7.0], [8.3, 7.0]]}
regions:
  # Where LILY stops, just inside the door.
  doorway: [[6.6, 6.15], [7.2, 6.15], [7.2, 6.65], [6.6, 6.65]]
poses:
  tommy-front: [1.2, 0.9, 0.0]
  tommy-back: [0.6, 6.5, 0.0]
