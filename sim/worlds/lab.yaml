# The CT-213 Lab 1 room: an empty 6.4 m x 4.8 m box with its corner at the origin.
# This is the default world; its wall rule is exactly the lab's.
kind: world
name: lab
description: The lab's empty 6.4 m x 4.8 m room.
room: {width: 6.4, height: 4.8}
starts:
  default: {x: 3.2, y: 2.4, theta: 0}
  corner: {x: 0.3, y: 0.3, theta: pi / 4}
