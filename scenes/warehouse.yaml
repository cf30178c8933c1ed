# A large warehouse hall that is not the paper's: six rows of racking split by cross aisles,
# two rows of columns, pallets in the marshalling strip by the loading doors, an L-shaped
# office block. Generated once (numpy seed 7) and then kept as data.
name: warehouse
description: >-
  40 x 24 m hall with racking rows, columns, pallets and two loading doors.
boundary: [[0, 0], [40, 0], [40, 24], [0, 24]]
wall_height: 8.0
doors:
  - {name: loading-door-1, at: [[8.5, 0], [11.5, 0]]}
  - {name: loading-door-2, at: [[26.5, 0], [29.5, 0]]}
obstacles:
  - {name: rack-1a, kind: shelf, height: 3.0, polygon: [[3, 7.5], [9.5, 7.5], [9.5, 8.6], [3, 8.6]]}
  - {name: rack-1b, kind: shelf, height: 3.0, polygon: [[11, 7.5], [17.5, 7.5], [17.5, 8.6], [11, 8.6]]}
  - {name: rack-1c, kind: shelf, height: 3.0, polygon: [[19, 7.5], [25.5, 7.5], [25.5, 8.6], [19, 8.6]]}
  - {name: rack-1d, kind: shelf, height: 3.0, polygon: [[27, 7.5], [33.5, 7.5], [33.5, 8.6], [27, 8.6]]}
  - {name: rack-2a, kind: shelf, height: 3.0, polygon: [[3, 10.0], [9.5, 10.0], [9.5, 11.1], [3, 11.1]]}
  - {name: rack-2b, kind: shelf, height: 3.0, polygon: [[11, 10.0], [17.5, 10.0], [17.5, 11.1], [11, 11.1]]}
  - {name: rack-2c, kind: shelf, height: 3.0, polygon: [[19, 10.0], [25.5, 10.0], [25.5, 11.1], [19, 11.1]]}
  - {name: rack-2d, kind: shelf, height: 3.0, polygon: [[27, 10.0], [33.5, 10.0], [33.5, 11.1], [27, 11.1]]}
  - {name: rack-3a, kind: shelf, height: 3.0, polygon: [[3, 12.5], [9.5, 12.5], [9.5, 13.6], [3, 13.6]]}
  - {name: rack-3b, kind: shelf, height: 3.0, polygon: [[11, 12.5], [17.5, 12.5], [17.5, 13.6], [11, 13.6]]}
  - {name: rack-3c, kind: shelf, height: 3.0, polygon: [[19, 12.5], [25.5, 12.5], [25.5, 13.6], [19, 13.6]]}
  - {name: rack-3d, kind: shelf, height: 3.0, polygon: [[27, 12.5], [33.5, 12.5], [33.5, 13.6], [27, 13.6]]}
  - {name: rack-4a, kind: shelf, height: 3.0, polygon: [[3, 15.0], [9.5, 15.0], [9.5, 16.1], [3, 16.1]]}
  - {name: rack-4b, kind: shelf, height: 3.0, polygon: [[11, 15.0], [17.5, 15.0], [17.5, 16.1], [11, 16.1]]}
  - {name: rack-4c, kind: shelf, height: 3.0, polygon: [[19, 15.0], [25.5, 15.0], [25.5, 16.1], [19, 16.1]]}
  - {name: rack-4d, kind: shelf, height: 3.0, polygon: [[27, 15.0], [33.5, 15.0], [33.5, 16.1], [27, 16.1]]}
  - {name: rack-5a, kind: shelf, height: 3.0, polygon: [[3, 17.5], [9.5, 17.5], [9.5, 18.6], [3, 18.6]]}
  - {name: rack-5b, kind: shelf, height: 3.0, polygon: [[11, 17.5], [17.5, 17.5], [17.5, 18.6], [11, 18.6]]}
  - {name: rack-5c, kind: shelf, height: 3.0, polygon: [[19, 17.5], [25.5, 17.5], [25.5, 18.6], [19, 18.6]]}
  - {name: rack-5d, kind: shelf, height: 3.0, polygon: [[27, 17.5], [33.5, 17.5], [33.5, 18.6], [27, 18.6]]}
  - {name: rack-6a, kind: shelf, height: 3.0, polygon: [[3, 20.0], [9.5, 20.0], [9.5, 21.1], [3, 21.1]]}
  - {name: rack-6b, kind: shelf, height: 3.0, polygon: [[11, 20.0], [17.5, 20.0], [17.5, 21.1], [11, 21.1]]}
  - {name: rack-6c, kind: shelf, height: 3.0, polygon: [[19, 20.0], [25.5, 20.0], [25.5, 21.1], [19, 21.1]]}
  - {name: rack-6d, kind: shelf, height: 3.0, polygon: [[27, 20.0], [33.5, 20.0], [33.5, 21.1], [27, 21.1]]}
  - {name: column-s1, kind: column, height: 6.0, polygon: [[1.8, 6.0], [2.2, 6.0], [2.2, 6.4], [1.8, 6.4]]}
  - {name: column-n1, kind: column, height: 6.0, polygon: [[1.8, 21.8], [2.2, 21.8], [2.2, 22.2], [1.8, 22.2]]}
  - {name: column-s2, kind: column, height: 6.0, polygon: [[7.8, 6.0], [8.2, 6.0], [8.2, 6.4], [7.8, 6.4]]}
  - {name: column-n2, kind: column, height: 6.0, polygon: [[7.8, 21.8], [8.2, 21.8], [8.2, 22.2], [7.8, 22.2]]}
  - {name: column-s3, kind: column, height: 6.0, polygon: [[13.8, 6.0], [14.2, 6.0], [14.2, 6.4], [13.8, 6.4]]}
  - {name: column-n3, kind: column, height: 6.0, polygon: [[13.8, 21.8], [14.2, 21.8], [14.2, 22.2], [13.8, 22.2]]}
  - {name: column-s4, kind: column, height: 6.0, polygon: [[19.8, 6.0], [20.2, 6.0], [20.2, 6.4], [19.8, 6.4]]}
  - {name: column-n4, kind: column, height: 6.0, polygon: [[19.8, 21.8], [20.2, 21.8], [20.2, 22.2], [19.8, 22.2]]}
  - {name: column-s5, kind: column, height: 6.0, polygon: [[25.8, 6.0], [26.2, 6.0], [26.2, 6.4], [25.8, 6.4]]}
  - {name: column-n5, kind: column, height: 6.0, polygon: [[25.8, 21.8], [26.2, 21.8], [26.2, 22.2], [25.8, 22.2]]}
  - {name: column-s6, kind: column, height: 6.0, polygon: [[31.8, 6.0], [32.2, 6.0], [32.2, 6.4], [31.8, 6.4]]}
  - {name: column-n6, kind: column, height: 6.0, polygon: [[31.8, 21.8], [32.2, 21.8], [32.2, 22.2], [31.8, 22.2]]}
  - {name: column-s7, kind: column, height: 6.0, polygon: [[37.8, 6.0], [38.2, 6.0], [38.2, 6.4], [37.8, 6.4]]}
  - {name: column-n7, kind: column, height: 6.0, polygon: [[37.8, 21.8], [38.2, 21.8], [38.2, 22.2], [37.8, 22.2]]}
  - {name: pallet-1, kind: pallet, height: 1.2, polygon: [[24.13, 3.89], [25.13, 3.89], [25.13, 5.09], [24.13, 5.09]]}
  - {name: pallet-2, kind: pallet, height: 1.2, polygon: [[33.32, 1.22], [34.32, 1.22], [34.32, 2.42], [33.32, 2.42]]}
  - {name: pallet-3, kind: pallet, height: 1.2, polygon: [[19.67, 2.86], [20.67, 2.86], [20.67, 4.06], [19.67, 4.06]]}
  - {name: pallet-4, kind: pallet, height: 1.2, polygon: [[37.59, 1.85], [38.79, 1.85], [38.79, 2.85], [37.59, 2.85]]}
  - {name: pallet-5, kind: pallet, height: 1.2, polygon: [[23.66, 1.33], [24.86, 1.33], [24.86, 2.33], [23.66, 2.33]]}
  - {name: pallet-6, kind: pallet, height: 1.2, polygon: [[1.14, 3.69], [2.34, 3.69], [2.34, 4.69], [1.14, 4.69]]}
  - {name: pallet-7, kind: pallet, height: 1.2, polygon: [[14.37, 2.99], [15.57, 2.99], [15.57, 3.99], [14.37, 3.99]]}
  - {name: pallet-8, kind: pallet, height: 1.2, polygon: [[17.29, 1.92], [18.49, 1.92], [18.49, 2.92], [17.29, 2.92]]}
  - {name: pallet-9, kind: pallet, height: 1.2, polygon: [[4.58, 4.1], [5.78, 4.1], [5.78, 5.1], [4.58, 5.1]]}
  - {name: pallet-10, kind: pallet, height: 1.2, polygon: [[33.34, 3.19], [34.54, 3.19], [34.54, 4.19], [33.34, 4.19]]}
  - {name: pallet-11, kind: pallet, height: 1.2, polygon: [[35.33, 2.86], [36.53, 2.86], [36.53, 3.86], [35.33, 3.86]]}
  - {name: pallet-12, kind: pallet, height: 1.2, polygon: [[21.26, 2.17], [22.26, 2.17], [22.26, 3.37], [21.26, 3.37]]}
  - {name: pallet-13, kind: pallet, height: 1.2, polygon: [[17.45, 4.14], [18.45, 4.14], [18.45, 5.34], [17.45, 5.34]]}
  - {name: pallet-14, kind: pallet, height: 1.2, polygon: [[2.12, 1.26], [3.32, 1.26], [3.32, 2.26], [2.12, 2.26]]}
  - {name: pallet-15, kind: pallet, height: 1.2, polygon: [[21.86, 4.03], [23.06, 4.03], [23.06, 5.03], [21.86, 5.03]]}
  - {name: pallet-16, kind: pallet, height: 1.2, polygon: [[5.93, 1.59], [7.13, 1.59], [7.13, 2.59], [5.93, 2.59]]}
  - {name: pallet-17, kind: pallet, height: 1.2, polygon: [[31.55, 3.22], [32.75, 3.22], [32.75, 4.22], [31.55, 4.22]]}
  - {name: pallet-18, kind: pallet, height: 1.2, polygon: [[6.48, 3.34], [7.48, 3.34], [7.48, 4.54], [6.48, 4.54]]}
  - {name: pallet-19, kind: pallet, height: 1.2, polygon: [[15.34, 1.28], [16.34, 1.28], [16.34, 2.48], [15.34, 2.48]]}
  - {name: pallet-20, kind: pallet, height: 1.2, polygon: [[3.85, 1.86], [5.05, 1.86], [5.05, 2.86], [3.85, 2.86]]}
  - {name: pallet-21, kind: pallet, height: 1.2, polygon: [[10.0, 22.8], [11.2, 22.8], [11.2, 23.8], [10.0, 23.8]]}
  - {name: pallet-22, kind: pallet, height: 1.2, polygon: [[16.0, 22.8], [17.0, 22.8], [17.0, 24.0], [16.0, 24.0]]}
  - {name: pallet-23, kind: pallet, height: 1.2, polygon: [[23.0, 22.8], [24.2, 22.8], [24.2, 23.8], [23.0, 23.8]]}
  - {name: office-block, kind: wall, height: 3.0, polygon: [[36.5, 17.5], [40, 17.5], [40, 24], [33.5, 24], [33.5, 23.4], [36.5, 23.4]]}
  - {name: charger, kind: machine, height: 1.5, polygon: [[0.0, 19.0], [0.8, 19.0], [0.8, 21.0], [0.0, 21.0]]}
regions:
  loading-bay-1: [[9.0, 0.4], [11.0, 0.4], [11.0, 1.6], [9.0, 1.6]]
  loading-bay-2: [[27.0, 0.4], [29.0, 0.4], [29.0, 1.6], [27.0, 1.6]]
  aisle-3: [[17.7, 13.7], [18.8, 13.7], [18.8, 14.8], [17.7, 14.8]]
poses:
  robot-north: [5.0, 23.0, 0.0]
  robot-aisle: [20.0, 11.8, 3.141592653589793]
  robot-south: [19.0, 0.6, 1.5707963267948966]
