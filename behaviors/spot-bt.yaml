# yaml-language-server: $schema=../docs/schema/bt.schema.json
# Spot cleaning, rate-limited. The lab's moves (straight ahead, an outward spiral, back
# off and turn on a bump), arranged so that spirals are spread over the room: a spiral
# lasts at most SPOT_TIME s (timeout), and after one the robot runs straight, bouncing
# off walls, for SPOT_EVERY s before the next (cooldown), so no spot is cleaned twice in
# a row. Cleaning runs in parallel with a battery budget: when BATTERY s have passed the
# parallel succeeds, halting whatever was cleaning, and the robot stops to be docked.
kind: bt
name: spot-bt
description: Rate-limited spot spirals between straight runs, under a battery budget.

constants:
  SPEED: 0.5                # forward speed, m/s
  TURN_SPEED: 2.0           # rad/s
  BACK_SPEED: -0.1
  BACK_TIME: 0.5
  SPIRAL_R0: 0.2            # initial spiral radius, m
  SPIRAL_GROWTH: 0.05       # m/s the radius grows (the lab's spiral)
  SPOT_TIME: 20.0           # s: longest spiral
  SPOT_EVERY: 25.0          # s of straight runs after a spiral before the next
  BATTERY: 1200.0           # s the battery lasts

variables:
  turn_time: 0.0

leaves:
  Battery:
    # Only watches the clock: it never drives, so it may run beside the cleaning.
    success: time >= BATTERY
  Bumped:
    type: condition
    when: bumper
  BackUp:
    on_enter: {turn_time: 'uniform(pi / 4, pi) / TURN_SPEED'}
    drive: {linear: BACK_SPEED, angular: 0}
    success: t >= BACK_TIME
  TurnAway:
    drive: {linear: 0, angular: TURN_SPEED}
    success: t >= turn_time
  Spiral:
    drive: {linear: SPEED, angular: 'SPEED / (SPIRAL_R0 + SPIRAL_GROWTH * t)'}
    failure: bumper
  Straight:
    drive: {linear: SPEED, angular: 0}
  Dock:
    drive: {linear: 0, angular: 0}

sim:
  duration: 600

ignore:
  never-finishes: docked, the robot waits to be picked up

tree:
  type: sequence
  name: root
  children:
    - type: parallel
      name: shift
      policy: one             # the first child to succeed ends the shift: only Battery can
      children:
        - Battery
        - type: repeat        # cleaning never ends by itself
          n: -1
          child:
            type: reactive_selector
            name: clean
            children:
              # A spot spiral whenever the last one is SPOT_EVERY s old; it ends at
              # SPOT_TIME s or at a bump, which starts the cooldown.
              - type: cooldown
                seconds: SPOT_EVERY
                child: {type: timeout, seconds: SPOT_TIME, child: Spiral}
              - {type: sequence, name: escape, children: [Bumped, BackUp, TurnAway]}
              - Straight
    - Dock
