# fsm-signed-turn.yaml: the lab's machine, but Rotate turns towards the sign of an angle
# drawn in [-pi, pi). README figures (600 s, seeds 0-9): 65.6 % mean coverage in `lab`
# (43-85 %), 58.3 % in `furnished-lab`, no stuck runs.
behavior: ../fsm-signed-turn.yaml
seeds: 0-9
duration: 600
expect:
  - name: GoBack follows every bump within one tick
    after: bumper
    then: in_state('GoBack')
    within: dt
  - name: Rotate turns at most half a turn (pi / ANGULAR_SPEED)
    after: entered('Rotate')
    then: left('Rotate')
    within: pi / ANGULAR_SPEED + 2 * dt
  - name: Rotate turns clockwise sometimes
    eventually: in_state('Rotate') and w < 0
  - name: Rotate turns counter-clockwise sometimes
    eventually: in_state('Rotate') and w > 0
  - name: lab coverage after 600 s (README 65.6 %)
    at: 600
    expect: coverage >= 0.60
    for: mean
  - name: never stuck or chattering
    no_faults: [stuck, chattering]
  - name: furnished-lab coverage after 600 s (README 58.3 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.50
    for: mean
  - name: never stuck in the furnished lab
    world: furnished-lab
    no_faults: [stuck]
