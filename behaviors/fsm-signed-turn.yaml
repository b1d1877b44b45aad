# yaml-language-server: $schema=../docs/schema/fsm.schema.json
# The lab's FSM with one fix: Rotate draws an angle in [-pi, pi) and turns in the
# direction of its sign, by its size. The lab's Rotate always turns counter-clockwise
# (its negative draws end the turn at once), which often sends the robot straight back
# into the wall it just hit.
kind: fsm
name: fsm-signed-turn
description: CT-213 Lab 1 Roomba FSM whose Rotate turns either way, by the drawn angle.

constants:
  MOVE_FORWARD_TIME: 3.0
  MOVE_IN_SPIRAL_TIME: 20.0
  GO_BACK_TIME: 0.5
  FORWARD_SPEED: 0.5
  BACKWARD_SPEED: -0.1
  INITIAL_RADIUS_SPIRAL: 0.2
  SPIRAL_FACTOR: 0.05
  ANGULAR_SPEED: 0.5

initial: MoveForward

states:
  MoveForward:
    drive: {linear: FORWARD_SPEED, angular: 0}
    transitions:
      - {when: bumper, to: GoBack}
      - {when: t > MOVE_FORWARD_TIME, to: MoveInSpiral}

  MoveInSpiral:
    drive:
      linear: FORWARD_SPEED
      angular: FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * t)
    transitions:
      - {when: bumper, to: GoBack}
      - {when: t > MOVE_IN_SPIRAL_TIME, to: MoveForward}

  GoBack:
    drive: {linear: BACKWARD_SPEED, angular: 0}
    transitions:
      - {when: t > GO_BACK_TIME, to: Rotate}

  Rotate:
    on_enter:
      turn_angle: uniform(-pi, pi)
    drive: {linear: 0, angular: sign(turn_angle) * ANGULAR_SPEED}
    transitions:
      - {when: t > abs(turn_angle) / ANGULAR_SPEED, to: MoveForward}
