# The lab's room with furniture: 20 obstacles. Table and chair legs are circles (the
# robot drives under the table top and between the legs where they are far enough
# apart), the sofa, bookshelf and armchair are rectangles (the armchair at an angle), and
# the corner shelf is a polygon. Gaps are either wide open, closed, or (between chair
# legs) just wider than the robot.
kind: world
name: furnished-lab
description: The lab's 6.4 m x 4.8 m room with a sofa, an armchair, a table and two chairs, shelves and clutter.
room: {width: 6.4, height: 4.8}
obstacles:
  - {type: rectangle, name: sofa, center: [1.1, 4.35], size: [2.2, 0.9]}
  - {type: rectangle, name: bookshelf, center: [0.15, 1.6], size: [0.3, 1.2]}
  - {type: rectangle, name: armchair, center: [5.4, 1.1], size: [0.8, 0.8], angle: pi / 6}
  - {type: polygon, name: corner-shelf, points: [[0, 0], [0.6, 0], [0, 0.6]]}
  # a 1.2 m x 0.8 m table
  - {type: circle, name: table-leg-1, center: [4.0, 3.0], radius: 0.025}
  - {type: circle, name: table-leg-2, center: [5.2, 3.0], radius: 0.025}
  - {type: circle, name: table-leg-3, center: [4.0, 3.8], radius: 0.025}
  - {type: circle, name: table-leg-4, center: [5.2, 3.8], radius: 0.025}
  # two chairs, legs 0.38 m apart: the robot (0.34 m) just fits between them
  - {type: circle, name: chair-1-leg-1, center: [4.41, 2.36], radius: 0.015}
  - {type: circle, name: chair-1-leg-2, center: [4.79, 2.36], radius: 0.015}
  - {type: circle, name: chair-1-leg-3, center: [4.41, 2.74], radius: 0.015}
  - {type: circle, name: chair-1-leg-4, center: [4.79, 2.74], radius: 0.015}
  - {type: circle, name: chair-2-leg-1, center: [4.41, 3.96], radius: 0.015}
  - {type: circle, name: chair-2-leg-2, center: [4.79, 3.96], radius: 0.015}
  - {type: circle, name: chair-2-leg-3, center: [4.41, 4.34], radius: 0.015}
  - {type: circle, name: chair-2-leg-4, center: [4.79, 4.34], radius: 0.015}
  # against the walls
  - {type: circle, name: bin, center: [2.2, 0.3], radius: 0.15}
  - {type: circle, name: plant, center: [6.1, 4.5], radius: 0.22}
  - {type: circle, name: floor-lamp, center: [2.9, 4.55], radius: 0.12}
  - {type: circle, name: stool, center: [2.6, 2.0], radius: 0.18}
labels:  # drawn in pictures
  - {text: sofa, at: [1.1, 4.35]}
  - {text: table, at: [4.6, 3.4]}
  - {text: chair, at: [4.6, 2.55]}
  - {text: chair, at: [4.6, 4.15]}
  - {text: armchair, at: [5.4, 1.1]}
starts:
  default: {x: 3.2, y: 2.4, theta: 0}
  by_the_sofa: {x: 3.0, y: 3.6, theta: pi}
