# A behavior using the extension: it slows down as a wall comes near (front_distance,
# smoothstep) and turns away before it falls off the floor's edge (cliff), so it never
# bumps. Needs `pip install docs/examples/roombactl-cliff`.
kind: fsm
name: cliff-aware
robot:
  sensors: [bumper, cliff, front_distance]
constants:
  CRUISE: 0.5
  TURN_SPEED: 1.5
initial: Cruise
states:
  Cruise:
    drive:
      linear: CRUISE * (0.2 + 0.8 * smoothstep(0.05, 0.6, min(front_distance, 1.0)))
      angular: 0
    transitions:
      - {when: cliff, to: Turn}
      - {when: bumper, to: Turn}
  Turn:
    on_enter:
      turn_time: uniform(0.8, 2.0)
    drive: {linear: 0, angular: TURN_SPEED}
    transitions:
      - {when: t > turn_time and not cliff, to: Cruise}
