# clean-and-dock.yaml: cleans for CLEAN_TIME (300 s), then goes home and docks. README:
# every seed 0-9 docks, 303-313 s in `lab`, 308-478 s in `furnished-lab`.
behavior: ../clean-and-dock.yaml
seeds: 0-9
duration: 600
expect:
  - name: it cleans first, with the included lab tree
    eventually: in_state('MoveForward')
    within: 1
  - name: it keeps cleaning until the time limit (within a tick; Work's t is a sum of dt)
    always: in_state('Work') or time >= 300 - dt
  - name: the time limit sends it home whatever it is doing
    after: time > 300.02
    then: in_state('GoHome') or in_state('Align') or in_state('Dock')
    within: 0.05
  - name: every seed docks in the lab within 20 s of the limit
    eventually: in_state('Dock')
    within: 320
  - name: every seed docks in the furnished lab within 600 s
    world: furnished-lab
    eventually: in_state('Dock')
    within: 600
  - name: never stuck or chattering
    no_faults: [stuck, chattering]
