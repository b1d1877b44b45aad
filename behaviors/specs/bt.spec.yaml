# What the lab's behavior tree (bt.yaml, selector root) promises: the same rules as the
# state machine, and the README's figures (coverage after 600 s over seeds 0-9: 69.2 %
# mean in `lab`, 48-84 %; 51.0 % in `furnished-lab`, no stuck run).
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
  # Rotate sets its command on entry (on_enter drive, as in the report), so even when it
  # draws a negative turn_time and succeeds on its first tick the robot turns for that
  # tick instead of keeping GoBack's command (seed 0, t = 101.317 s).
  - name: it only ever drives backwards in GoBack
    always: v >= 0 or in_state('GoBack')
  - name: lab coverage after 600 s (README 69.2 %)
    at: 600
    expect: coverage >= 0.62
    for: mean
  - name: every lab run covers 45 % in 600 s
    at: 600
    expect: coverage >= 0.45
  - name: never stuck, chattering or in a restart loop in the lab
    no_faults: [stuck, chattering, restart-loop]
  - name: furnished-lab coverage after 600 s (README 51.0 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.45
    for: mean
  - name: most furnished-lab runs never get stuck (README 0 in 10)
    world: furnished-lab
    no_faults: [stuck]
    for: {fraction: 0.7}
