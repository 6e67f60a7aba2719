#!/usr/bin/env bash
# One-command set-up from a bare machine: system packages SAPIEN needs to render on a CPU,
# a virtual environment, CPU torch first (so mani-skill does not pull a CUDA build), then
# the package with its test extras.
#   usage: bash scripts/setup.sh [VENV_DIR]   (default: .venv at the repo root)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${1:-${AZ_VENV:-$repo/.venv}}"
python_bin="${PYTHON:-python3.11}"
command -v "$python_bin" >/dev/null 2>&1 || python_bin=python3

# --- system packages: Vulkan loader + Mesa lavapipe >= 24.3 --------------------------------
codename="$( . /etc/os-release 2>/dev/null; echo "${VERSION_CODENAME:-unknown}")"
apt_cmds=()
debian_uris() {
  # URIs of the machine's existing main Debian source (deb822 or one-line format).
  local f
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    awk -v cn="$codename" '
      /^URIs:/ {u=$0; sub(/^URIs:[ \t]*/, "", u)}
      /^Suites:/ {s=$0}
      /^$/ { if (s ~ ("[ \t]" cn "([ \t]|$)") && u != "") print u; u=""; s="" }
      END { if (s ~ ("[ \t]" cn "([ \t]|$)") && u != "") print u }' "$f"
  done
  if [ -f /etc/apt/sources.list ]; then
    awk -v cn="$codename" '$1=="deb" && $3==cn {print $2}' /etc/apt/sources.list
  fi
}
if [ "$codename" = "bookworm" ]; then
  uris="$(debian_uris | head -n 1)"
  if [ -z "$uris" ]; then
    echo "setup: no existing Debian apt source for '$codename' found; add bookworm-backports by hand" >&2
    exit 1
  fi
  backports_file=/etc/apt/sources.list.d/az-manipulator-backports.sources
  apt_cmds+=("printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' '$uris' > $backports_file")
  apt_cmds+=("apt-get update")
  apt_cmds+=("DEBIAN_FRONTEND=noninteractive apt-get install -y -t bookworm-backports mesa-vulkan-drivers libvulkan1 libgl1 libegl1 libgomp1 libusb-1.0-0")
  apt_cmds+=("DEBIAN_FRONTEND=noninteractive apt-get install -y chromium")
else
  apt_cmds+=("apt-get update")
  apt_cmds+=("DEBIAN_FRONTEND=noninteractive apt-get install -y mesa-vulkan-drivers libvulkan1 libgl1 libegl1 libgomp1 libusb-1.0-0 chromium")
fi

have_lavapipe() { ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 && \
  dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | awk -F'[.:-]' '{exit !($1>24 || ($1==24 && $2>=3))}'; }
if [ "${AZ_SKIP_APT:-0}" = "1" ]; then
  echo "setup: AZ_SKIP_APT=1, not touching system packages"
elif have_lavapipe && command -v chromium >/dev/null 2>&1; then
  # chromium: the report tests open the HTML report headless
  echo "setup: Mesa lavapipe >= 24.3 and chromium already installed"
elif [ "$(id -u)" = "0" ]; then
  for c in "${apt_cmds[@]}"; do echo "+ $c"; bash -c "$c"; done
else
  echo "setup: not root; run these as root, then run this script again:" >&2
  for c in "${apt_cmds[@]}"; do echo "  sudo bash -c \"$c\"" >&2; done
  exit 1
fi

# --- Python environment ----------------------------------------------------------------------
if [ ! -x "$venv/bin/python" ]; then
  echo "+ $python_bin -m venv $venv"
  "$python_bin" -m venv "$venv"
fi
py="$venv/bin/python"
"$py" -m pip install -q --upgrade pip
echo "+ pip install torch==2.13.0 (CPU build)"
"$py" -m pip install -q torch==2.13.0
echo "+ pip install -e $repo[test]"
"$py" -m pip install -q -e "$repo[test]"
"$venv/bin/az-manipulator" doctor || true
echo "setup: done. Activate with: source $venv/bin/activate"
