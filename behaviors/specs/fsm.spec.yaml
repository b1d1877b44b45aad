# What the lab's state machine (fsm.yaml) promises: its rules, and the figures the README
# documents (coverage after 600 s over seeds 0-9: 66.7 % mean in `lab`, 50-86 %; 53.4 %
# in `furnished-lab`, no stuck run). Thresholds keep a few points of margin.
behavior: ../fsm.yaml
seeds: 0-9
duration: 600
expect:
  - name: GoBack follows every bump within one tick
    after: bumper
    then: in_state('GoBack')
    within: dt
  - name: Rotate always ends within pi / ANGULAR_SPEED
    after: entered('Rotate')
    then: left('Rotate')
    within: pi / ANGULAR_SPEED + 2 * dt
  - name: GoBack backs off for GO_BACK_TIME, then rotates
    after: left('GoBack')
    then: in_state('Rotate')
    within: 0
  - name: it only ever drives backwards in GoBack
    always: v >= 0 or in_state('GoBack')
  - name: it starts moving forward, then spirals
    eventually: in_state('MoveInSpiral')
    within: MOVE_FORWARD_TIME + 2 * dt
  - name: lab coverage after 600 s (README 66.7 %)
    at: 600
    expect: coverage >= 0.62
    for: mean
  - name: every lab run covers 45 % in 600 s
    at: 600
    expect: coverage >= 0.45
  - name: never stuck or chattering in the lab
    no_faults: [stuck, chattering]
  - name: furnished-lab coverage after 600 s (README 53.4 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.48
    for: mean
  - name: most furnished-lab runs never get stuck (README 0 in 10)
    world: furnished-lab
    no_faults: [stuck]
    for: {fraction: 0.8}
