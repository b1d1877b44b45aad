"""Hand-written baselines for the benchmark: the lab's FSM and its behavior tree as plain
Python loops over local variables, on the same simulator (clamp, exact arc, lab walls),
the way a careful programmer would write them without any framework.

They import nothing from the project, so that run as a script they measure a bare Python
process. Each returns ``(x, y, theta, bumps)`` after ``steps`` steps, which the benchmark
compares with the engine's final pose to show that both computed the same trajectory.
The simulator step is written out inside each loop on purpose: a hand-written baseline
calls no helper per step, so sharing that code would make the baseline slower.

    python benchmarks/handwritten.py fsm 1200000 [--seed N]
"""

from __future__ import annotations

import math
import random
import sys

DT = 1.0 / 60.0
WIDTH, HEIGHT, RADIUS = 6.4, 4.8, 0.17
VMAX, WMAX = 1.0, 2.0

MOVE_FORWARD_TIME = 3.0
MOVE_IN_SPIRAL_TIME = 20.0
GO_BACK_TIME = 0.5
FORWARD_SPEED = 0.5
BACKWARD_SPEED = -0.1
INITIAL_RADIUS_SPIRAL = 0.2
SPIRAL_FACTOR = 0.05
ANGULAR_SPEED = 0.5

FORWARD, SPIRAL, BACK, ROTATE = 0, 1, 2, 3

# Each baseline below inlines the simulator step in its loop, as the engine's generated
# loop does: a function call per step would slow the baseline and flatter the engine.
# ``sim_step`` is the same step as a function, for twins whose own cost dwarfs one call.


def sim_step(x: float, y: float, theta: float, v: float, w: float):
    """Clamp, move by dt (exact arc), walls: the new ``(x, y, theta, bumper)``."""
    v = min(max(v, -VMAX), VMAX)
    w = min(max(w, -WMAX), WMAX)
    half = w * DT / 2
    if -0.001 < w < 0.001:
        x += v * DT * math.cos(theta + half)
        y += v * DT * math.sin(theta + half)
    else:
        chord = 2 * v / w
        s = math.sin(half)
        x += chord * math.cos(theta + half) * s
        y += chord * math.sin(theta + half) * s
    theta += w * DT
    hit = False
    if x - RADIUS <= 0.0:
        x, hit = RADIUS, True
    elif x + RADIUS >= WIDTH:
        x, hit = WIDTH - RADIUS, True
    if y - RADIUS <= 0.0:
        y, hit = RADIUS, True
    elif y + RADIUS >= HEIGHT:
        y, hit = HEIGHT - RADIUS, True
    return x, y, theta, hit


def run_fsm(steps: int, seed: int = 0) -> tuple[float, float, float, int]:
    """The FSM: transitions in order; the first true one enters its target (t = 0, not
    advanced on that tick), otherwise t += dt; then the current state's drive."""
    uniform = random.Random(seed).uniform
    cos, sin = math.cos, math.sin
    turn_limit = math.pi / ANGULAR_SPEED
    x, y, theta = 3.2, 2.4, 0.0
    v = w = 0.0
    bumper = False
    bumps = 0
    state, t, turn_time = FORWARD, 0.0, 0.0
    for _ in range(steps):
        # Behavior: transitions (an entered state keeps t = 0 this tick, otherwise the
        # timer advances), then the current state's drive.
        if state == FORWARD:
            if bumper:
                state, t = BACK, 0.0
            elif t > MOVE_FORWARD_TIME:
                state, t = SPIRAL, 0.0
            else:
                t += DT
        elif state == SPIRAL:
            if bumper:
                state, t = BACK, 0.0
            elif t > MOVE_IN_SPIRAL_TIME:
                state, t = FORWARD, 0.0
            else:
                t += DT
        elif state == BACK:
            if t > GO_BACK_TIME:
                state, t = ROTATE, 0.0
                turn_time = uniform(-turn_limit, turn_limit)
            else:
                t += DT
        elif t > turn_time:
            state, t = FORWARD, 0.0
        else:
            t += DT
        if state == FORWARD:
            v, w = FORWARD_SPEED, 0.0
        elif state == SPIRAL:
            v, w = FORWARD_SPEED, FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * t)
        elif state == BACK:
            v, w = BACKWARD_SPEED, 0.0
        else:
            v, w = 0.0, ANGULAR_SPEED
        # Simulator: clamp, move, walls.
        v = min(max(v, -VMAX), VMAX)
        w = min(max(w, -WMAX), WMAX)
        half = w * DT / 2
        if -0.001 < w < 0.001:
            x += v * DT * cos(theta + half)
            y += v * DT * sin(theta + half)
        else:
            chord = 2 * v / w
            s = sin(half)
            x += chord * cos(theta + half) * s
            y += chord * sin(theta + half) * s
        theta += w * DT
        hit = False
        if x - RADIUS <= 0.0:
            x, hit = RADIUS, True
        elif x + RADIUS >= WIDTH:
            x, hit = WIDTH - RADIUS, True
        if y - RADIUS <= 0.0:
            y, hit = RADIUS, True
        elif y + RADIUS >= HEIGHT:
            y, hit = HEIGHT - RADIUS, True
        if hit and not bumper:
            bumps += 1
        bumper = hit
    return x, y, theta, bumps


def run_bt(steps: int, seed: int = 0) -> tuple[float, float, float, int]:
    """The tree selector root -> sequence node1 [MoveForward, MoveInSpiral], sequence node2
    [GoBack, Rotate] with memory composites, written out by hand: ``leaf`` is the running
    leaf (one at a time in this tree), ``fresh`` says it must be entered first. As in the
    lab report, MoveForward, GoBack and Rotate set their command when entered; only
    MoveInSpiral drives while it runs. A finished leaf hands over within the tick; the
    next tick after the root finishes restarts at MoveForward."""
    uniform = random.Random(seed).uniform
    cos, sin = math.cos, math.sin
    turn_limit = math.pi / ANGULAR_SPEED
    x, y, theta = 3.2, 2.4, 0.0
    v = w = 0.0
    bumper = False
    bumps = 0
    leaf, fresh, t, turn_time = FORWARD, True, 0.0, 0.0
    for _ in range(steps):
        while True:
            if fresh:
                fresh, t = False, 0.0
                if leaf == FORWARD:
                    v, w = FORWARD_SPEED, 0.0
                elif leaf == BACK:
                    v, w = BACKWARD_SPEED, 0.0
                elif leaf == ROTATE:
                    turn_time = uniform(-turn_limit, turn_limit)
                    v, w = 0.0, ANGULAR_SPEED
            if leaf == FORWARD:
                if bumper:  # FAILURE: node1 fails, the selector tries node2
                    leaf, fresh = BACK, True
                    continue
                if t > MOVE_FORWARD_TIME:  # SUCCESS: on to MoveInSpiral
                    leaf, fresh = SPIRAL, True
                    continue
            elif leaf == SPIRAL:
                if bumper:
                    leaf, fresh = BACK, True
                    continue
                if t > MOVE_IN_SPIRAL_TIME:  # node1 and the root succeed
                    leaf, fresh = FORWARD, True
                    break
                v, w = FORWARD_SPEED, FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * t)
            elif leaf == BACK:
                if t > GO_BACK_TIME:
                    leaf, fresh = ROTATE, True
                    continue
            elif t > turn_time:  # node2 and the root succeed
                leaf, fresh = FORWARD, True
                break
            t += DT
            break
        v = min(max(v, -VMAX), VMAX)
        w = min(max(w, -WMAX), WMAX)
        half = w * DT / 2
        if -0.001 < w < 0.001:
            x += v * DT * cos(theta + half)
            y += v * DT * sin(theta + half)
        else:
            chord = 2 * v / w
            s = sin(half)
            x += chord * cos(theta + half) * s
            y += chord * sin(theta + half) * s
        theta += w * DT
        hit = False
        if x - RADIUS <= 0.0:
            x, hit = RADIUS, True
        elif x + RADIUS >= WIDTH:
            x, hit = WIDTH - RADIUS, True
        if y - RADIUS <= 0.0:
            y, hit = RADIUS, True
        elif y + RADIUS >= HEIGHT:
            y, hit = HEIGHT - RADIUS, True
        if hit and not bumper:
            bumps += 1
        bumper = hit
    return x, y, theta, bumps


def run_fsm_tuned(steps: int, seed: int = 0) -> tuple[float, float, float, int]:
    """The FSM as fast as plain CPython goes: everything a local, clamps and walls as
    inline comparisons (no min/max calls), constants folded by hand, the state's drive
    set where the state is entered. The same arithmetic as ``run_fsm`` in the same order,
    so the final pose is bit-identical: the practical limit of a Python loop."""
    uniform = random.Random(seed).uniform
    cos, sin = math.cos, math.sin
    dt = DT
    turn_limit = math.pi / ANGULAR_SPEED
    lo_x, hi_x, lo_y, hi_y = RADIUS, WIDTH - RADIUS, RADIUS, HEIGHT - RADIUS
    x, y, theta = 3.2, 2.4, 0.0
    bumper = False
    bumps = 0
    state, t, turn_time = 0, 0.0, 0.0
    v, w = FORWARD_SPEED, 0.0
    for _ in range(steps):
        # An entered state keeps t = 0 this tick; otherwise the timer advances.
        if state == 0:
            if bumper:
                state, t, v, w = 2, 0.0, BACKWARD_SPEED, 0.0
            elif t > 3.0:
                state, t, v = 1, 0.0, FORWARD_SPEED
                w = 0.5 / (0.2 + 0.05 * t)
            else:
                t += dt
        elif state == 1:
            if bumper:
                state, t, v, w = 2, 0.0, BACKWARD_SPEED, 0.0
            elif t > 20.0:
                state, t, v, w = 0, 0.0, FORWARD_SPEED, 0.0
            else:
                t += dt
                w = 0.5 / (0.2 + 0.05 * t)
        elif state == 2:
            if t > 0.5:
                state, t, v, w = 3, 0.0, 0.0, ANGULAR_SPEED
                turn_time = uniform(-turn_limit, turn_limit)
            else:
                t += dt
        elif t > turn_time:
            state, t, v, w = 0, 0.0, FORWARD_SPEED, 0.0
        else:
            t += dt
        vc = v if -1.0 <= v <= 1.0 else (1.0 if v > 1.0 else -1.0)
        wc = w if -2.0 <= w <= 2.0 else (2.0 if w > 2.0 else -2.0)
        half = wc * dt / 2
        if -0.001 < wc < 0.001:
            x += vc * dt * cos(theta + half)
            y += vc * dt * sin(theta + half)
        else:
            s = sin(half)
            chord = 2 * vc / wc
            x += chord * cos(theta + half) * s
            y += chord * sin(theta + half) * s
        theta += wc * dt
        if x - 0.17 <= 0.0 or x + 0.17 >= 6.4 or y - 0.17 <= 0.0 or y + 0.17 >= 4.8:
            if x - 0.17 <= 0.0:
                x = lo_x
            elif x + 0.17 >= 6.4:
                x = hi_x
            if y - 0.17 <= 0.0:
                y = lo_y
            elif y + 0.17 >= 4.8:
                y = hi_y
            if not bumper:
                bumps += 1
            bumper = True
        else:
            bumper = False
    return x, y, theta, bumps


LOOPS = {"fsm": run_fsm, "bt": run_bt, "fsm-tuned": run_fsm_tuned}


def main(argv: list[str]) -> int:
    usage = "usage: handwritten.py fsm|fsm-tuned|bt STEPS [--seed N]"
    if len(argv) not in (2, 4) or argv[0] not in LOOPS or (len(argv) == 4 and argv[2] != "--seed"):
        print(usage, file=sys.stderr)
        return 2
    seed = int(argv[3]) if len(argv) == 4 else 0
    x, y, theta, bumps = LOOPS[argv[0]](int(argv[1]), seed)
    print(f"final pose {x!r} {y!r} {theta!r}, {bumps} bumps")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
