# yaml-language-server: $schema=../docs/schema/fsm.schema.json
# The Roomba finite state machine of ITA CT-213 Lab 1, exactly as the lab describes it:
# move forward, then spiral; on a bump go back, rotate by a random amount, start again.
kind: fsm
name: roomba-lab-fsm
description: CT-213 Lab 1 Roomba state machine (forward, spiral, go back, rotate).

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
      turn_time: uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED)
    drive: {linear: 0, angular: ANGULAR_SPEED}
    transitions:
      - {when: t > turn_time, to: MoveForward}
