"""The shipped example extension (docs/examples/roombactl-cliff), installed for real with
pip into a temporary folder, then used from a behavior file through the command line:
its entry points are found in the installed metadata, nothing else tells roombactl."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "docs" / "examples" / "roombactl-cliff"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps"]
    proc = subprocess.run(
        [*pip, "--target", str(target), str(EXAMPLE)],
        capture_output=True,
        text=True,
        env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"},
    )
    assert proc.returncode == 0, proc.stderr
    assert (target / "roombactl_cliff").is_dir()
    return target


def roombactl(*args: str, site: Path | None) -> subprocess.CompletedProcess:
    paths = [str(site)] if site else []
    paths += [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    return subprocess.run(
        [sys.executable, "-m", "roombactl", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
    )


def test_behavior_files_can_use_the_installed_extension(installed):
    behavior = "docs/examples/roombactl-cliff/cliff.yaml"
    ok = roombactl("validate", behavior, site=installed)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.strip() == f"{behavior}: ok"
    # Not installed: the same file names an unknown function and unknown sensors.
    missing = roombactl("validate", behavior, site=None)
    assert missing.returncode == 1
    assert "robot.sensors[1]: unknown sensor 'cliff'" in missing.stderr
    assert "unknown function 'smoothstep'" in missing.stderr

    ran = roombactl("run", behavior, "--duration", "60", "--json", "--no-coverage", site=installed)
    assert ran.returncode == 0, ran.stderr
    states = {s["name"]: s for s in json.loads(ran.stdout)["states"]}
    assert states["Turn"]["entries"] > 0  # the cliff sensor fired

    trace = roombactl("trace", behavior, "--duration", "30", "--format", "csv", site=installed)
    assert trace.returncode == 0, trace.stderr
    rows = [line.split(",") for line in trace.stdout.splitlines()[1:]]
    for row in rows:
        x, y, theta, v = (float(c) for c in row[2:6])
        if row[8] != "Cruise":
            continue
        # v = CRUISE * (0.2 + 0.8 * smoothstep(0.05, 0.6, min(front_distance, 1))),
        # the front range measured plainly in the lab's 6.4 m x 4.8 m box.
        dx, dy = math.cos(theta), math.sin(theta)
        ox, oy = x + 0.17 * dx, y + 0.17 * dy
        hits = [(6.4 - ox) / dx if dx > 0 else math.inf, -ox / dx if dx < 0 else math.inf]
        hits += [(4.8 - oy) / dy if dy > 0 else math.inf, -oy / dy if dy < 0 else math.inf]
        front = min(min(hits), 1.0)
        u = min(max((front - 0.05) / 0.55, 0.0), 1.0)
        assert math.isclose(v, 0.5 * (0.2 + 0.8 * u * u * (3 - 2 * u)), rel_tol=1e-9)
