#!/usr/bin/env bash
# Installs Debian's Chromium (+ chromedriver) for the real-browser Meshcat tests
# (tests/browser.py drives /usr/lib/chromium/chromium through playwright; never
# `playwright install`). Idempotent: does nothing when the browser is present.
# Must run as root.
set -euo pipefail

if [[ -x /usr/lib/chromium/chromium ]]; then
    echo "install_browser.sh: /usr/lib/chromium/chromium already present"
    exit 0
fi
if [[ "$(id -u)" -ne 0 ]]; then
    echo "install_browser.sh: must run as root to apt-get install chromium" >&2
    exit 1
fi
apt-get update
DEBIAN_FRONTEND=noninteractive apt-get install -y chromium chromium-driver
