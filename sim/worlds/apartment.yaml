# A small L-shaped apartment: a living room, a bedroom and a study, joined by doorways
# 0.8 m and 0.85 m wide in 10 cm interior walls. The outline is a polygon; the interior
# walls are rectangles, so the doorways are the gaps between them.
kind: world
name: apartment
description: L-shaped 8 m x 6 m apartment, three rooms joined by 0.8 m and 0.85 m doorways.
room:
  points: [[0, 0], [8, 0], [8, 4.5], [5, 4.5], [5, 6], [0, 6]]
obstacles:
  # living room | bedroom wall, doorway y 1.0 to 1.8
  - {type: rectangle, name: wall-bedroom-south, center: [5.0, 0.5], size: [0.1, 1.0]}
  - {type: rectangle, name: wall-bedroom-north, center: [5.0, 3.15], size: [0.1, 2.7]}
  # living room | study wall, doorway x 2.0 to 2.85
  - {type: rectangle, name: wall-study-west, center: [1.0, 3.5], size: [2.0, 0.1]}
  - {type: rectangle, name: wall-study-east, center: [3.9, 3.5], size: [2.1, 0.1]}
  # living room
  - {type: rectangle, name: sofa, center: [1.2, 0.45], size: [2.0, 0.9]}
  - {type: rectangle, name: armchair, center: [4.3, 2.6], size: [0.8, 0.8], angle: -pi / 8}
  - {type: circle, name: coffee-table-leg-1, center: [1.0, 1.6], radius: 0.02}
  - {type: circle, name: coffee-table-leg-2, center: [2.0, 1.6], radius: 0.02}
  - {type: circle, name: coffee-table-leg-3, center: [1.0, 2.2], radius: 0.02}
  - {type: circle, name: coffee-table-leg-4, center: [2.0, 2.2], radius: 0.02}
  # bedroom
  - {type: rectangle, name: bed, center: [7.0, 3.4], size: [2.0, 1.6], angle: pi / 2}
  - {type: rectangle, name: wardrobe, center: [7.7, 0.8], size: [0.6, 1.2]}
  - {type: circle, name: nightstand, center: [6.0, 4.2], radius: 0.2}
  # study
  - {type: rectangle, name: desk, center: [0.4, 4.8], size: [0.7, 1.4]}
  - {type: polygon, name: bookcase, points: [[3.6, 6.0], [5.0, 6.0], [5.0, 4.6], [4.7, 4.6], [4.7, 5.7], [3.6, 5.7]]}
  - {type: circle, name: desk-chair, center: [1.1, 4.8], radius: 0.22}
starts:
  default: {x: 3.2, y: 2.4, theta: 0}
  bedroom: {x: 6.5, y: 1.2, theta: pi / 2}
  study: {x: 2.5, y: 4.6, theta: 0}
