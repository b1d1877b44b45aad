# yaml-language-server: $schema=../docs/schema/bt.schema.json
# The CT-213 Lab 1 Roomba behavior as a behavior tree. The lab's report built all three
# composites as sequences; with a sequence at the root a bump fails the whole tree and the
# robot stays pinned to the wall (see tests/fixtures/bt_all_sequences.yaml). The root here
# is the selector the lab intends.
kind: bt
name: roomba-lab-bt
description: CT-213 Lab 1 Roomba behavior tree (selector of two sequences).

constants:
  MOVE_FORWARD_TIME: 3.0
  MOVE_IN_SPIRAL_TIME: 20.0
  GO_BACK_TIME: 0.5
  FORWARD_SPEED: 0.5
  BACKWARD_SPEED: -0.1
  INITIAL_RADIUS_SPIRAL: 0.2
  SPIRAL_FACTOR: 0.05
  ANGULAR_SPEED: 0.5

# As in the report (sections 2.1-2.4): MoveForward, GoBack and Rotate set their command
# once, when they are entered; only MoveInSpiral drives on every tick it runs.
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
  GoBack:
    on_enter:
      drive: {linear: BACKWARD_SPEED, angular: 0}
    success: t > GO_BACK_TIME
  Rotate:
    on_enter:
      turn_time: uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED)
      drive: {linear: 0, angular: ANGULAR_SPEED}
    success: t > turn_time

tree:
  type: selector
  name: root
  children:
    - {type: sequence, name: node1, children: [MoveForward, MoveInSpiral]}
    - {type: sequence, name: node2, children: [GoBack, Rotate]}
