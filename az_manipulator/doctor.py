"""``az-manipulator doctor``: what this machine has, and what it lacks to run the tasks."""
from __future__ import annotations

import glob
import importlib.metadata as md
import platform
import subprocess
import sys

PACKAGES = ("mani-skill", "sapien", "gymnasium", "numpy", "scipy", "drake", "open3d", "py_trees", "torch", "ray")


def _version(pkg: str) -> str:
    try:
        return md.version(pkg)
    except md.PackageNotFoundError:
        return "not installed"


def _mesa_version() -> str | None:
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "mesa-vulkan-drivers"],
                             capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def install_hint() -> str:
    codename = ""
    try:
        for line in open("/etc/os-release"):
            if line.startswith("VERSION_CODENAME="):
                codename = line.split("=", 1)[1].strip()
    except OSError:
        pass
    if codename == "bookworm":
        return ("Debian 12's Mesa (22.3) lavapipe is too old; SAPIEN needs Mesa >= 24.3. Run as root:\n"
                "  bash scripts/setup.sh   (adds bookworm-backports with your existing Debian mirror and installs\n"
                "  mesa-vulkan-drivers libvulkan1 from it: apt-get install -t bookworm-backports mesa-vulkan-drivers libvulkan1)")
    return "Install a Vulkan driver: as root, apt-get install mesa-vulkan-drivers libvulkan1 (Mesa >= 24.3), or a GPU driver."


def probe_render_device() -> tuple[bool, str]:
    """Try to create SAPIEN's render system in a subprocess (a failure can abort the process)."""
    code = ("import sapien, sapien.render as r\n"
            "d = r.RenderSystem().device\n"
            "print(d.name if hasattr(d, 'name') else d)\n")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return False, "timed out creating a render device"
    if out.returncode == 0:
        return True, out.stdout.strip().splitlines()[-1] if out.stdout.strip() else "unknown device"
    err = (out.stderr or out.stdout).strip().splitlines()
    return False, err[-1] if err else f"exit code {out.returncode}"


def main(argv=None) -> int:
    print(f"python: {platform.python_version()} ({sys.executable})")
    for pkg in PACKAGES:
        print(f"{pkg}: {_version(pkg)}")
    icds = sorted(glob.glob("/usr/share/vulkan/icd.d/*.json"))
    print(f"vulkan ICDs: {', '.join(icds) if icds else 'none'}")
    print(f"mesa-vulkan-drivers: {_mesa_version() or 'not installed'}")
    ok, what = probe_render_device()
    if ok:
        print(f"render device: OK ({what})")
        return 0
    print(f"render device: NOT FOUND ({what})")
    print(install_hint())
    return 1
