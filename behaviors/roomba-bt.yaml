# yaml-language-server: $schema=../docs/schema/bt.schema.json
# A Roomba-style cleaner as a behavior tree. It spirals out from the start until its
# first bump or SPIRAL_TIME, whichever comes first, then works in rounds (CYCLE s): wall following with the right-side wall
# sensor (FOLLOW_TIME s), then criss-crossing the room in straight lines. On a bump it
# backs off and turns away from the side it bumped: by a random angle while
# criss-crossing, to the left while following a wall (so that the wall ends up on its
# right). The reactive root gives the bump handler priority over every mode.
kind: bt
name: roomba-bt
description: Spiral, wall following and random bounce, switching modes over time.

constants:
  SPEED: 0.5                # forward speed, m/s
  TURN_SPEED: 2.0           # rad/s, the robot's maximum
  BACK_SPEED: -0.2
  BACK_TIME: 0.3
  DEPART_TIME: 0.3
  SPIRAL_TIME: 30.0         # the first spiral, s
  SPIRAL_R0: 0.15           # initial spiral radius, m
  SPIRAL_PITCH: 0.3         # m the radius grows per turn: a little under the robot's width
  CYCLE: 60.0               # s: one round of wall following then criss-crossing
  FOLLOW_TIME: 15.0         # s of wall following at the start of each round
  BOUNCE_MIN: 0.5           # rad: the random turn after a bump while criss-crossing ...
  BOUNCE_MAX: pi            # ... is drawn from [BOUNCE_MIN, BOUNCE_MAX]
  WALL_TARGET: 0.03         # m, distance kept between the right side and the wall
  WALL_GAIN: 6.0            # rad/s per metre of distance error
  CORNER_TURN: 1.6          # rad/s: arc to the right where the wall ends (around corners)
  CORNER_TIME: 3.0          # s of arcing before giving up and searching straight ahead
  MIN_STINT: 0.4            # s: shortest follow or arc

variables:
  turn_dir: 1.0             # +1 turn left (counter-clockwise), -1 turn right
  turn_time: 0.0
  spiral_done: 0.0          # set by the first bump: the start spiral is over

leaves:
  Bumped:
    type: condition
    when: bumper
  BackUp:
    on_enter:
      spiral_done: 1.0
      # Away from the bumped side; a head-on bump picks a side at random. While
      # following a wall, always left, keeping the wall on the right.
      turn_dir: >-
        1.0 if time % CYCLE < FOLLOW_TIME else (-1.0 if bumper_left and not bumper_right else
        (1.0 if bumper_right and not bumper_left else sign(uniform(-1, 1))))
      turn_time: >-
        uniform(0.6, 1.2) / TURN_SPEED if time % CYCLE < FOLLOW_TIME
        else uniform(BOUNCE_MIN, BOUNCE_MAX) / TURN_SPEED
    drive: {linear: BACK_SPEED, angular: 0}
    # Still pressed after backing a little: the contact is behind, so stop backing.
    success: t >= BACK_TIME or (t >= 0.1 and bumper)
  TurnAway:
    drive: {linear: 0, angular: turn_dir * TURN_SPEED}
    success: t >= turn_time
  Depart:
    # Leave the contact before the bumper is checked again (it stays pressed while the
    # robot touches something, e.g. behind it).
    drive: {linear: SPEED, angular: 0}
    success: t >= DEPART_TIME or (t >= 0.1 and bumper)
  StartSpiral:
    type: condition
    when: time < SPIRAL_TIME and spiral_done < 0.5
  Spiral:
    drive:
      linear: SPEED
      # r(t) = sqrt(r0^2 + pitch * speed * t / pi): the radius grows by one pitch per turn
      angular: SPEED / sqrt(SPIRAL_R0 ** 2 + SPIRAL_PITCH * SPEED * t / pi)
  InFollowRound:
    type: condition
    when: time % CYCLE < FOLLOW_TIME
  FollowWall:
    # Proportional control on the distance; the command is clamped to the robot's limits.
    drive:
      linear: SPEED
      angular: clamp(WALL_GAIN * (WALL_TARGET - wall_distance), -CORNER_TURN, TURN_SPEED)
    # Each of these runs a little while at least: thin legs flicker in and out of sight.
    failure: t > MIN_STINT and wall_distance > 1
  ArcRight:
    drive: {linear: SPEED, angular: -CORNER_TURN}
    success: t > MIN_STINT and wall_distance < 1
    failure: t > CORNER_TIME
  SeekWall:
    drive: {linear: SPEED, angular: 0}
    success: wall_distance < 1
  CrissCross:
    drive: {linear: SPEED, angular: 0}

robot:
  sensors: [bumper, bumper_left, bumper_right, wall_distance]

sim:
  duration: 600

tree:
  type: reactive_selector
  name: root
  children:
    - {type: sequence, name: escape, children: [Bumped, BackUp, TurnAway, Depart]}
    - {type: reactive_sequence, name: spiral, children: [StartSpiral, Spiral]}
    - type: reactive_sequence
      name: follow
      children:
        - InFollowRound
        - {type: selector, name: track, children: [FollowWall, ArcRight, SeekWall]}
    - CrissCross
