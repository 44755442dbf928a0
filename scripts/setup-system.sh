#!/usr/bin/env bash
# Install the Debian packages pointloc needs when they are missing (open3d needs libusb;
# offscreen VTK/pyvista needs EGL and Mesa; a venv needs python3-venv on Debian's Python).
set -euo pipefail
PKGS=(libusb-1.0-0 libgl1 libegl1 libegl-mesa0 libgl1-mesa-dri)
if ! command -v python3 >/dev/null 2>&1; then
    PKGS+=(python3 python3-venv)
elif ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    PKGS+=(python3-venv)
fi
missing=()
for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi
echo "setup-system: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup-system: need root (or sudo) to apt-get install ${missing[*]}" >&2; exit 1; }
    SUDO="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
