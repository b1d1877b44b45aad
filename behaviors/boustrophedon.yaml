# yaml-language-server: $schema=../docs/schema/fsm.schema.json
# Lane-by-lane (boustrophedon) cleaning with odometry: drive a straight lane holding the
# heading until the bumper, back off, turn towards the next lane, shift one lane width,
# turn back and drive the next lane the other way. A shift blocked by something small
# (a leg) is retried once a little further back along the lane. When a shift stays
# blocked, that side of the sweep is done: the robot crosses back over the sweep to where
# it began and sweeps the other side. With both sides done it wanders off in a random
# direction to the next obstacle and starts a new sweep there, along the room's axes, so
# later sweeps reach the floor that furniture hid from earlier ones.
kind: fsm
name: boustrophedon
description: Systematic lane-by-lane cleaning using odometry, with random relocation between sweeps.

constants:
  SPEED: 0.5                # m/s along lanes and shifts
  LANE: 0.3                 # lane spacing, m: a little under the robot's 0.34 m width
  TURN_SPEED: 2.0           # rad/s, the robot's maximum
  HEADING_GAIN: 4.0         # rad/s per radian of heading error while driving
  TURN_GAIN: 8.0            # rad/s per radian while turning in place
  ALIGNED: 0.02             # rad: a turn is done within this of its target
  BACK_SPEED: -0.2
  BACK_TIME: 0.25
  LANE_TIMEOUT: 30.0        # s: a lane longer than this (never bumping) ends anyway
  SIDESTEP: 0.25            # m to step back along the lane before retrying a shift

variables:
  heading: 0.0              # heading of the current lane
  shift: pi / 2             # heading of the shift between lanes
  sx: 0.0                   # where the shift started
  sy: 0.0
  turn: 0.0                 # signed wander turn, rad
  sweep_x: 0.0              # where the current sweep began
  sweep_y: 0.0
  flipped: 0.0              # 1 once the sweep has turned back to do its other side
  retried: 0.0              # 1 once this shift has side-stepped an obstacle

initial: NewSweep

states:
  Lane:
    drive: {linear: SPEED, angular: HEADING_GAIN * wrap_angle(heading - theta)}
    transitions:
      - {when: bumper or t > LANE_TIMEOUT, to: BackFromLane}

  BackFromLane:
    drive: {linear: BACK_SPEED, angular: 0}
    transitions:
      - {when: t >= BACK_TIME, to: TurnToShift}

  TurnToShift:
    drive:
      linear: 0
      angular: clamp(TURN_GAIN * wrap_angle(shift - theta), -TURN_SPEED, TURN_SPEED)
    transitions:
      - {when: abs(wrap_angle(shift - theta)) < ALIGNED, to: Shift}

  Shift:
    on_enter: {sx: x, sy: y}
    drive: {linear: SPEED, angular: HEADING_GAIN * wrap_angle(shift - theta)}
    transitions:
      # Blocked before a full lane width: this sweep is done.
      - {when: bumper, to: BackFromShift}
      - {when: (x - sx) * cos(shift) + (y - sy) * sin(shift) >= LANE, to: TurnToLane}

  TurnToLane:
    on_enter: {heading: wrap_angle(heading + pi), retried: 0}
    drive:
      linear: 0
      angular: clamp(TURN_GAIN * wrap_angle(heading - theta), -TURN_SPEED, TURN_SPEED)
    transitions:
      - {when: abs(wrap_angle(heading - theta)) < ALIGNED, to: Lane}

  BackFromShift:
    drive: {linear: BACK_SPEED, angular: 0}
    transitions:
      - {when: t >= BACK_TIME and retried < 0.5, to: TurnToSidestep}
      - {when: t >= BACK_TIME and flipped < 0.5, to: TurnToReturn}
      - {when: t >= BACK_TIME, to: WanderTurn}

  # Something small (a leg, a stool) may block the shift: step back along the lane and
  # try once more beside it.
  TurnToSidestep:
    drive:
      linear: 0
      angular: clamp(TURN_GAIN * wrap_angle(heading + pi - theta), -TURN_SPEED, TURN_SPEED)
    transitions:
      - {when: abs(wrap_angle(heading + pi - theta)) < ALIGNED, to: Sidestep}

  Sidestep:
    on_enter: {retried: 1}
    drive: {linear: SPEED, angular: HEADING_GAIN * wrap_angle(heading + pi - theta)}
    transitions:
      - {when: bumper or t * SPEED >= SIDESTEP, to: TurnToShift}

  # One side of the sweep is done: cross back over it to where the sweep began and
  # sweep the other side.
  TurnToReturn:
    drive:
      linear: 0
      angular: clamp(TURN_GAIN * wrap_angle(shift + pi - theta), -TURN_SPEED, TURN_SPEED)
    transitions:
      - {when: abs(wrap_angle(shift + pi - theta)) < ALIGNED, to: Return}

  Return:
    drive: {linear: SPEED, angular: HEADING_GAIN * wrap_angle(shift + pi - theta)}
    transitions:
      - {when: bumper, to: BackFromReturn}
      - {when: (x - sweep_x) * cos(shift) + (y - sweep_y) * sin(shift) <= -LANE, to: Flip}

  BackFromReturn:
    drive: {linear: BACK_SPEED, angular: 0}
    transitions:
      - {when: t >= BACK_TIME, to: Flip}

  Flip:
    on_enter: {shift: wrap_angle(shift + pi), flipped: 1}
    drive:
      linear: 0
      angular: clamp(TURN_GAIN * wrap_angle(heading - theta), -TURN_SPEED, TURN_SPEED)
    transitions:
      - {when: abs(wrap_angle(heading - theta)) < ALIGNED, to: Lane}

  # The sweep is over (the wall, or furniture, blocks the next lane): wander off in a
  # random direction to the next obstacle, and start a new sweep from there.
  WanderTurn:
    on_enter: {turn: "uniform(-pi, pi)"}
    drive: {linear: 0, angular: sign(turn) * TURN_SPEED}
    transitions:
      - {when: t >= abs(turn) / TURN_SPEED, to: Wander}

  Wander:
    drive: {linear: SPEED, angular: 0}
    transitions:
      - {when: bumper or t > LANE_TIMEOUT, to: BackFromWander}

  BackFromWander:
    drive: {linear: BACK_SPEED, angular: 0}
    transitions:
      - {when: t >= BACK_TIME, to: NewSweep}

  NewSweep:
    # Lanes run along the room's axes, starting away from what was just bumped; the
    # shifts go to a random side.
    on_enter:
      heading: wrap_angle(pi / 2 * floor((theta + pi) / (pi / 2) + 0.5))
      shift: wrap_angle(heading + (pi / 2 if uniform(-1, 1) > 0 else -pi / 2))
      sweep_x: x
      sweep_y: y
      flipped: 0
    drive:
      linear: 0
      angular: clamp(TURN_GAIN * wrap_angle(heading - theta), -TURN_SPEED, TURN_SPEED)
    transitions:
      - {when: abs(wrap_angle(heading - theta)) < ALIGNED, to: Lane}

sim:
  duration: 600
