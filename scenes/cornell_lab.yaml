# The Cornell Robotics and Vision Laboratory as in Briggs & Donald (2000), section 6.1 and
# Figure 15: a hand-made map of furniture footprints. The paper gives no dimensions; this is a
# lab of about 11 x 8 m with one doorway on the east wall. LILY stops in `doorway`; TOMMY starts
# at `tommy-west` or `tommy-east`, on different sides of the room, from neither of which the
# doorway can be seen (section 6.5).
name: cornell-robotics-lab
description: >-
  Robotics lab of the paper's Figure 15 (reconstructed): desks, chairs, couches, bookshelves
  and cabinets as footprints with heights; the doorway on the east wall.
boundary: [[0, 0], [11, 0], [11, 8], [0, 8]]
wall_height: 2.4
doors:
  - {name: east-door, at: [[11, 5.5], [11, 6.5]]}
obstacles:
  # South-west: an L-shaped run of desks along the south and west walls, with chairs.
  - {name: desk-run-sw, kind: desk, height: 0.75,
     polygon: [[0.3, 0.3], [4.0, 0.3], [4.0, 1.0], [1.0, 1.0], [1.0, 3.0], [0.3, 3.0]]}
  - {name: chair-sw-1, kind: chair, height: 0.9, polygon: [[1.3, 1.3], [1.7, 1.3], [1.7, 1.7], [1.3, 1.7]]}
  - {name: chair-sw-2, kind: chair, height: 0.9, polygon: [[3.3, 1.3], [3.7, 1.3], [3.7, 1.7], [3.3, 1.7]]}
  # West: a tall bookshelf standing out into the room, and a filing cabinet on the wall.
  - {name: bookshelf-west, kind: bookshelf, height: 1.9,
     polygon: [[2.6, 3.0], [3.0, 3.0], [3.0, 5.5], [2.6, 5.5]]}
  - {name: cabinet-west, kind: cabinet, height: 1.3,
     polygon: [[0.3, 4.8], [0.8, 4.8], [0.8, 5.6], [0.3, 5.6]]}
  # North-west: a couch with arms (open to the south) and its coffee table.
  - {name: couch, kind: couch, height: 0.8,
     polygon: [[0.8, 6.5], [1.0, 6.5], [1.0, 7.2], [2.8, 7.2], [2.8, 6.5], [3.0, 6.5],
               [3.0, 7.7], [0.8, 7.7]]}
  - {name: coffee-table, kind: table, height: 0.45,
     polygon: [[1.4, 5.6], [2.4, 5.6], [2.4, 6.1], [1.4, 6.1]]}
  # Centre: two desks with chairs.
  - {name: desk-centre-1, kind: desk, height: 0.75, polygon: [[4.5, 3.0], [6.0, 3.0], [6.0, 3.8], [4.5, 3.8]]}
  - {name: desk-centre-2, kind: desk, height: 0.75, polygon: [[4.5, 4.6], [6.0, 4.6], [6.0, 5.4], [4.5, 5.4]]}
  - {name: chair-c-1, kind: chair, height: 0.9, polygon: [[4.9, 2.5], [5.3, 2.5], [5.3, 2.9], [4.9, 2.9]]}
  - {name: chair-c-2, kind: chair, height: 0.9, polygon: [[4.9, 5.5], [5.3, 5.5], [5.3, 5.9], [4.9, 5.9]]}
  - {name: chair-c-3, kind: chair, height: 0.9, polygon: [[6.2, 3.2], [6.6, 3.2], [6.6, 3.6], [6.2, 3.6]]}
  # North wall: bookshelves and a cabinet.
  - {name: bookshelf-north, kind: bookshelf, height: 2.0, polygon: [[4.0, 7.6], [6.5, 7.6], [6.5, 8.0], [4.0, 8.0]]}
  - {name: cabinet-north, kind: cabinet, height: 1.2, polygon: [[7.0, 7.5], [7.8, 7.5], [7.8, 8.0], [7.0, 8.0]]}
  # South-east: an L-shaped workstation with its chair, and a workbench on the south wall.
  - {name: workstation, kind: desk, height: 0.75,
     polygon: [[6.8, 1.6], [8.0, 1.6], [8.0, 2.2], [7.4, 2.2], [7.4, 3.0], [6.8, 3.0]]}
  - {name: chair-se, kind: chair, height: 0.9, polygon: [[7.6, 2.5], [8.0, 2.5], [8.0, 2.9], [7.6, 2.9]]}
  - {name: workbench, kind: desk, height: 0.9, polygon: [[8.0, 0.3], [10.7, 0.3], [10.7, 1.0], [8.0, 1.0]]}
  # East: a bookshelf from the east wall that hides the doorway from the south-east corner.
  - {name: bookshelf-east, kind: bookshelf, height: 1.9, polygon: [[8.6, 4.4], [11.0, 4.4], [11.0, 4.8], [8.6, 4.8]]}
  # North-east: a table with a chair, and the printer beside the door.
  - {name: table-ne, kind: table, height: 0.75, polygon: [[8.5, 6.9], [9.6, 6.9], [9.6, 7.6], [8.5, 7.6]]}
  - {name: chair-ne, kind: chair, height: 0.9, polygon: [[8.8, 6.4], [9.2, 6.4], [9.2, 6.8], [8.8, 6.8]]}
  - {name: printer, kind: machine, height: 1.1, polygon: [[10.3, 7.3], [10.9, 7.3], [10.9, 7.9], [10.3, 7.9]]}
regions:
  # Where LILY stops, just inside the door (section 6.4).
  doorway: [[10.25, 5.7], [10.75, 5.7], [10.75, 6.3], [10.25, 6.3]]
  # A failure region for EDR examples: beside the door, behind the printer's line.
  beside-door: [[10.25, 6.5], [10.75, 6.5], [10.75, 7.1], [10.25, 7.1]]
poses:
  tommy-west: [1.8, 4.2, 0.0]
  tommy-east: [10.2, 2.6, 1.5707963267948966]
