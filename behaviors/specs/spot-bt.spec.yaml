# spot-bt.yaml: rate-limited spot spirals under a battery budget. README: 87.3 % coverage
# in `lab` after 600 s (81-90 %), 74.8 % in `furnished-lab` (68-80 %), never stuck.
behavior: ../spot-bt.yaml
seeds: 0-9
duration: 600
expect:
  - name: it starts with a spiral
    eventually: in_state('Spiral')
    within: 1
  - name: it backs up only while escaping
    always: v >= 0 or in_state('escape')
  - name: the battery outlasts the run, so it never docks
    never: in_state('Dock')
  - name: lab coverage after 600 s is at least 85 % (README 87.3 %)
    at: 600
    expect: coverage >= 0.85
    for: mean
  - name: never stuck, chattering or in a restart loop
    no_faults: [stuck, chattering, restart-loop]
  - name: furnished-lab coverage after 600 s is at least 72 % (README 74.8 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.72
    for: mean
