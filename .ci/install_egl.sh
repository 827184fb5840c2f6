#!/usr/bin/env bash
# Installs the Debian EGL libraries (libglvnd's libEGL and Mesa's EGL vendor)
# that Drake's RenderEngineVtk needs to render depth and label images
# headless, with no display (tests/test_depth_camera.py). Idempotent: does
# nothing when both packages are installed. Must run as root.
set -euo pipefail

if dpkg -s libegl1 libegl-mesa0 >/dev/null 2>&1; then
    echo "install_egl.sh: libegl1 and libegl-mesa0 already installed"
    exit 0
fi
if [[ "$(id -u)" -ne 0 ]]; then
    echo "install_egl.sh: must run as root to apt-get install libegl1 libegl-mesa0" >&2
    exit 1
fi
apt-get update
DEBIAN_FRONTEND=noninteractive apt-get install -y libegl1 libegl-mesa0
