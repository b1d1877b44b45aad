# yaml-language-server: $schema=../docs/schema/fsm.schema.json
# Clean for CLEAN_TIME seconds, then go back to where the run started and dock there.
# Cleaning is an included behavior (parts/cleaning.yaml: the lab's tree), which includes
# the lab's escape manoeuvre (parts/escape.yaml); the trip home includes the same file
# again, as its own instance. The time limit is written once, on the compound state
# Work: whatever cleaning is doing, it fires. Reaching the start pose ends the run in
# the final state Dock.
kind: fsm
name: clean-and-dock
description: Clean for a while, then head back to the start pose and dock (composed).

constants:
  CLEAN_TIME: 300.0       # s of cleaning before heading home
  HOME_RADIUS: 0.1        # m: close enough to the start position
  HEADING_TOLERANCE: 0.05 # rad
  SPEED: 0.4              # m/s on the way home
  TURN_GAIN: 2.0          # rad/s per rad of heading error
  MAX_TURN: 1.5           # rad/s
  SIDESTEP_TIME: 1.5      # s straight ahead after an escape, before aiming again

variables:
  home_x: 0.0
  home_y: 0.0
  home_theta: 0.0

initial: Work

states:
  Work:
    on_enter: {home_x: x, home_y: y, home_theta: theta}  # the start pose
    transitions:
      - {when: t > CLEAN_TIME, to: GoHome}
    initial: Clean
    states:
      Clean:
        tree: {include: parts/cleaning.yaml}

  GoHome:
    transitions:
      - {when: "hypot(home_x - x, home_y - y) < HOME_RADIUS", to: Align}
    initial: Face
    states:
      Face:
        drive:
          linear: 0
          angular: "clamp(TURN_GAIN * wrap_angle(atan2(home_y - y, home_x - x) - theta), -MAX_TURN, MAX_TURN)"
        transitions:
          - {when: "abs(wrap_angle(atan2(home_y - y, home_x - x) - theta)) < HEADING_TOLERANCE", to: Approach}
      Approach:
        drive:
          linear: SPEED
          angular: "clamp(TURN_GAIN * wrap_angle(atan2(home_y - y, home_x - x) - theta), -MAX_TURN, MAX_TURN)"
        transitions:
          - {when: bumper, to: Escape}
      Escape:
        tree: {include: parts/escape.yaml, name: escape_home}
        transitions:
          - {when: tree_status == success, to: Sidestep}
      Sidestep:
        drive: {linear: SPEED, angular: 0}
        transitions:
          - {when: bumper, to: Escape}
          - {when: t > SIDESTEP_TIME, to: Face}

  Align:
    drive:
      linear: 0
      angular: "clamp(TURN_GAIN * wrap_angle(home_theta - theta), -MAX_TURN, MAX_TURN)"
    transitions:
      - {when: "abs(wrap_angle(home_theta - theta)) < HEADING_TOLERANCE", to: Dock}

  Dock:
    on_enter: {drive: {linear: 0, angular: 0}}
    final: success

sim:
  duration: 900   # a limit: the run ends when it docks
