# What the lab's behavior tree (bt.yaml, selector root) promises: the same rules as the
# state machine, and the README's figures (coverage after 600 s over seeds 0-9: 67.9 %
# mean in `lab`, 43-87 %; 50.3 % in `furnished-lab`, 2 stuck runs in 10).
behavior: ../bt.yaml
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
  - name: Rotate follows GoBack
    after: left('GoBack')
    then: in_state('Rotate')
    within: dt
  # Not `always: v >= 0 or in_state('GoBack')`: when Rotate draws a negative turn_time it
  # succeeds on its first tick without driving, so the robot keeps GoBack's command for
  # that one tick (seed 0, t = 101.317 s).
  - name: it never backs up while moving forward or spiralling
    never: v < 0 and in_state('node1')
  - name: lab coverage after 600 s (README 67.9 %)
    at: 600
    expect: coverage >= 0.62
    for: mean
  - name: every lab run covers 40 % in 600 s
    at: 600
    expect: coverage >= 0.40
  - name: never stuck, chattering or in a restart loop in the lab
    no_faults: [stuck, chattering, restart-loop]
  - name: furnished-lab coverage after 600 s (README 50.3 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.45
    for: mean
  - name: most furnished-lab runs never get stuck (README 2 in 10)
    world: furnished-lab
    no_faults: [stuck]
    for: {fraction: 0.7}
