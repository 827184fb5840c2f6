#!/usr/bin/env bash
# Installs what the two-process LCM tests need to keep their multicast
# traffic inside a private network namespace (tests/test_lcm_processes.py):
# unshare (util-linux) and ip (iproute2). Idempotent: does nothing when both
# commands exist. Must run as root to install.
set -euo pipefail

if command -v unshare >/dev/null 2>&1 && command -v ip >/dev/null 2>&1; then
    echo "install_netns.sh: unshare and ip already installed"
    exit 0
fi
if [[ "$(id -u)" -ne 0 ]]; then
    echo "install_netns.sh: must run as root to apt-get install util-linux iproute2" >&2
    exit 1
fi
apt-get update
DEBIAN_FRONTEND=noninteractive apt-get install -y util-linux iproute2
