# yaml-language-server: $schema=../../docs/schema/bt.schema.json
# The lab's behavior tree with its escape manoeuvre included from escape.yaml: move
# forward, then spiral; on a bump, the included escape. Standalone it cleans forever.
kind: bt
name: cleaning
description: The lab's tree, its escape manoeuvre included from escape.yaml.

constants:
  MOVE_FORWARD_TIME: 3.0
  MOVE_IN_SPIRAL_TIME: 20.0
  FORWARD_SPEED: 0.5
  INITIAL_RADIUS_SPIRAL: 0.2
  SPIRAL_FACTOR: 0.05

leaves:
  MoveForward:
    on_enter:
      drive: {linear: FORWARD_SPEED, angular: 0}
    failure: bumper
    success: t > MOVE_FORWARD_TIME
  MoveInSpiral:
    drive:
      linear: FORWARD_SPEED
      angular: FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * t)
    failure: bumper
    success: t > MOVE_IN_SPIRAL_TIME

tree:
  type: selector
  name: root
  children:
    - {type: sequence, name: clean, children: [MoveForward, MoveInSpiral]}
    - {include: escape.yaml}
