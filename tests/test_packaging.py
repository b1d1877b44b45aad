"""The wheel: one import package, ``roombactl``, and nothing else.

Builds the real wheel once (hatchling, through pip) from a copy of the repository into
which a stale ``build/`` folder and stray root files were dropped, checks its file list,
then installs it into one fresh virtual environment beside a throwaway distribution that
ships top-level ``cli``, ``engine`` and ``sim`` modules, and runs the installed command.
Slow (a wheel build, a venv): marked ``slow`` so `pytest -m "not slow"` can skip it
while editing; CI runs it.
"""

from __future__ import annotations

import base64
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ROOT_FILES = ["__init__.py", "__main__.py", "cli.py", "py.typed"]
PACKAGES = ["engine", "sim"]
VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
SKIP_DIRS = {".git", "__pycache__", "build", "dist", ".pytest_cache", ".mypy_cache", ".ruff_cache"}

pytestmark = pytest.mark.slow


def _copy_repo(dest: Path) -> None:
    def ignore(folder: str, names: list[str]) -> set[str]:
        return {n for n in names if n in SKIP_DIRS or n.startswith(".venv") or n.endswith(".pyc")}

    shutil.copytree(ROOT, dest, ignore=ignore)


def _expected_files(src: Path) -> set[str]:
    files = {f"roombactl/{name}" for name in ROOT_FILES}
    for package in PACKAGES:
        for path in (src / package).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                files.add("roombactl/" + path.relative_to(src).as_posix())
    return files


def _clean_env() -> dict[str, str]:
    """No PYTHONPATH: the installed package must stand on its own."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


def _handmade_wheel(folder: Path) -> Path:
    """A throwaway distribution with generic top-level modules: cli/, engine/, sim.py.
    Written by hand (a wheel is a zip with a RECORD): no build, no network."""
    name, version = "clashing_toplevel", "1.0"
    dist_info = f"{name}-{version}.dist-info"
    files = {
        "cli/__init__.py": "def entry():\n    raise SystemExit('the wrong cli')\n",
        "engine/__init__.py": "WHO = 'the wrong engine'\n",
        "sim.py": "WHO = 'the wrong sim'\n",
        f"{dist_info}/METADATA": f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n",
        f"{dist_info}/WHEEL": "Wheel-Version: 1.0\nGenerator: hand\nRoot-Is-Purelib: true\n"
        "Tag: py3-none-any\n",
    }
    record = []
    for path, text in files.items():
        digest = hashlib.sha256(text.encode()).digest()
        b64 = base64.urlsafe_b64encode(digest).rstrip(b"=").decode()
        record.append(f"{path},sha256={b64},{len(text.encode())}")
    record.append(f"{dist_info}/RECORD,,")
    files[f"{dist_info}/RECORD"] = "\n".join(record) + "\n"
    wheel = folder / f"{name}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as zf:
        for path, text in files.items():
            zf.writestr(path, text)
    return wheel


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, Path]:
    """(wheel, source copy): built from a copy holding a stale build/ and stray files."""
    base = tmp_path_factory.mktemp("packaging")
    src = base / "src"
    _copy_repo(src)
    # What setuptools used to leave behind: modules deleted from the source long ago.
    for stale in ["build/lib/roombactl/engine/deleted_module.py", "build/lib/cli.py"]:
        (src / stale).parent.mkdir(parents=True, exist_ok=True)
        (src / stale).write_text("raise ImportError('stale')\n")
    (src / "scratch.py").write_text("print('not part of the package')\n")
    (src / "conftest.py").write_text("# a stray root file\n")
    out = base / "wheels"
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(out)],
        capture_output=True,
        text=True,
        env=_clean_env(),
        cwd=base,
    )
    assert proc.returncode == 0, proc.stderr
    (wheel,) = out.glob("roombactl-*.whl")
    return wheel, src


def test_the_wheel_ships_only_the_roombactl_package(built):
    wheel, src = built
    names = set(zipfile.ZipFile(wheel).namelist())
    dist_info = {n for n in names if n.split("/")[0].endswith(".dist-info")}
    shipped = names - dist_info
    assert {n.split("/")[0] for n in shipped} == {"roombactl"}
    # Exactly the package's files: no stale build/ module, no stray root file, no tests.
    assert shipped == _expected_files(src)
    assert not [n for n in names if "deleted_module" in n or n.endswith("scratch.py")]
    assert "roombactl/sim/worlds/lab.yaml" in shipped  # package data ships
    assert "roombactl/py.typed" in shipped
    entry_points = next(n for n in dist_info if n.endswith("entry_points.txt"))
    script = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    listed = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert f"roombactl = {script['roombactl']}" in listed


def test_installed_beside_generic_top_level_modules_it_still_works(built, tmp_path):
    wheel, _ = built
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    clash = _handmade_wheel(tmp_path)
    env = _clean_env()
    pip = [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps"]
    for to_install in (clash, wheel):
        proc = subprocess.run(
            [*pip, "--no-index", str(to_install)],
            capture_output=True,
            text=True,
            env=env,
        )
        assert proc.returncode == 0, proc.stderr
    # The dependencies come from the environment running the tests, through a .pth file
    # written after the install (so that pip does not find roombactl there already, when
    # that environment has it): the install itself is offline, from the wheel just built.
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    (Path(site) / "zz_test_deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    # The clashing modules really are importable by their generic names ...
    who = subprocess.run(
        [str(python), "-c", "import engine, sim; print(engine.WHO, '/', sim.WHO)"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert who.stdout.strip() == "the wrong engine / the wrong sim"
    # ... and roombactl does not care.
    script = bindir / ("roombactl.exe" if os.name == "nt" else "roombactl")
    version = subprocess.run(
        [str(script), "--version"], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert version.returncode == 0, version.stderr
    assert version.stdout.strip() == f"roombactl, version {VERSION}"
    behavior = ROOT / "behaviors" / "fsm.yaml"
    checked = subprocess.run(
        [str(python), "-m", "roombactl", "validate", str(behavior)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert checked.returncode == 0, checked.stderr
    assert checked.stdout.strip() == f"{behavior}: ok"
    api = subprocess.run(
        [str(python), "-c", "import roombactl; print(roombactl.__version__, roombactl.__file__)"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert api.returncode == 0, api.stderr
    assert api.stdout.split()[0] == VERSION
    assert Path(api.stdout.split()[1]).is_relative_to(venv)
