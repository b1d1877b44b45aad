# roomba-bt.yaml: spiral, wall following, criss-cross bounces. Its targets (README):
# >= 90 % coverage in `lab` after 600 s (92.8 % mean, 91-95 %), >= 80 % in
# `furnished-lab` (84.7 %, 79-88 %), never stuck.
behavior: ../roomba-bt.yaml
seeds: 0-9
duration: 600
expect:
  - name: a bump starts the escape within one tick
    after: bumper and not in_state('escape')
    then: in_state('BackUp')
    within: dt
  - name: it backs up only while escaping
    always: v >= 0 or in_state('escape')
  - name: it starts with a spiral
    eventually: in_state('Spiral')
    within: 1
  - name: lab coverage after 600 s is at least 90 % (README 92.8 %)
    at: 600
    expect: coverage >= 0.90
    for: mean
  - name: every lab run covers 88 % in 600 s
    at: 600
    expect: coverage >= 0.88
  - name: never stuck, chattering or in a restart loop
    no_faults: [stuck, chattering, restart-loop]
  - name: furnished-lab coverage after 600 s is at least 80 % (README 84.7 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.80
    for: mean
  - name: never stuck in the furnished lab
    world: furnished-lab
    no_faults: [stuck]
