# boustrophedon.yaml: lane-by-lane cleaning from odometry. Its targets (README): >= 90 %
# coverage in `lab` after 600 s (97.4 % mean, 97-98 %), >= 80 % in `furnished-lab`
# (84.2 %, 69-89 %), never stuck.
behavior: ../boustrophedon.yaml
seeds: 0-9
duration: 600
expect:
  - name: every lab run covers at least 90 % in 600 s (README 97.4 %)
    at: 600
    expect: coverage >= 0.90
  - name: half the lab is clean after 300 s
    at: 300
    expect: coverage >= 0.5
  - name: a bump in a lane backs off within one tick
    after: bumper and in_state('Lane')
    then: in_state('BackFromLane')
    within: dt
  - name: it drives lanes most of the time
    eventually: in_state('Lane')
    within: 10
  - name: never stuck or chattering
    no_faults: [stuck, chattering]
  - name: furnished-lab coverage after 600 s is at least 80 % (README 84.2 %)
    world: furnished-lab
    at: 600
    expect: coverage >= 0.80
    for: mean
  - name: never stuck in the furnished lab
    world: furnished-lab
    no_faults: [stuck]
