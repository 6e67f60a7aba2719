"""The configs ship inside the package: a wheel built from the sources, unpacked away from the
repository, finds and loads every policy variant of every task."""
from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TASK_ENVS = ("OpenCabinetDrawer-v0", "OpenCabinetDoor-v0", "PushChair-v0", "MoveBucket-v0")


@pytest.fixture(scope="module")
def unpacked_wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"  # a copy, so the build's egg-info and build/ stay out of the checkout
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "user_solution.py"):
        shutil.copy(REPO / name, src / name)
    shutil.copytree(REPO / "az_manipulator", src / "az_manipulator",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(tmp / "dist"), str(src)], check=True, capture_output=True, text=True)
    (wheel,) = (tmp / "dist").glob("az_manipulator-*.whl")
    out = tmp / "site"
    with zipfile.ZipFile(wheel) as z:
        z.extractall(out)
    return out


def test_wheel_holds_every_config(unpacked_wheel):
    configs = unpacked_wheel / "az_manipulator" / "configs"
    shipped = sorted(str(p.relative_to(configs)) for p in configs.rglob("*.yaml"))
    in_repo = sorted(str(p.relative_to(REPO / "az_manipulator" / "configs"))
                     for p in (REPO / "az_manipulator" / "configs").rglob("*.yaml"))
    assert shipped == in_repo and len(shipped) >= 8


def test_every_variant_loads_from_the_unpacked_wheel(unpacked_wheel, tmp_path):
    script = textwrap.dedent(f"""
        import az_manipulator, user_solution
        from az_manipulator.config import policy_variants
        assert az_manipulator.__file__.startswith({str(unpacked_wheel)!r}), az_manipulator.__file__
        loaded = []
        for env in {TASK_ENVS!r}:
            task = env.split("-")[0]
            variants = policy_variants(task)
            assert variants[0] == "default" and "paper" in variants, variants
            for v in variants:
                policy = user_solution.UserPolicy(env, config=v)
                assert policy._impl.config.variant == v, (env, v, policy._impl.config.variant)
                loaded.append(f"{{task}}/{{v}}")
        print(" ".join(loaded))
    """)
    run = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True,
                         env={"PYTHONPATH": str(unpacked_wheel), "PATH": "/usr/bin:/bin",
                              "OMP_NUM_THREADS": "1", "HOME": str(Path.home())})
    assert run.returncode == 0, run.stderr[-3000:]
    assert len(run.stdout.split()) == 2 * len(TASK_ENVS)
