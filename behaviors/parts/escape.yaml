# yaml-language-server: $schema=../../docs/schema/bt.schema.json
# The lab's escape manoeuvre, on its own: back off, then rotate by a random amount
# (CT-213 Lab 1). Included by parts/cleaning.yaml and by clean-and-dock.yaml's trip home,
# each use a separate instance with its own timers and turn; it also runs standalone.
kind: bt
name: escape
description: The lab's escape manoeuvre (go back, rotate by a random amount).

constants:
  GO_BACK_TIME: 0.5
  BACKWARD_SPEED: -0.1
  ANGULAR_SPEED: 0.5

variables:
  turn_time: 0.0

leaves:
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
  type: sequence
  name: escape
  children: [GoBack, Rotate]
