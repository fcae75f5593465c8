#!/usr/bin/env bash
# Idempotent: the Python packages that exist only on PyPI, in build/venv (never system-wide):
# cantools (decodes candump logs with the project's DBC) and lcm (Python LCM bindings, wire format
# identical to Debian's 1.3.1, for scripts/lcmlog_summary.py and svoc-console), aiohttp (svoc-console's
# HTTP + WebSocket server), selenium (drives Debian's headless chromium in the console tests) and lizard
# (function length and complexity, scripts/function_size.sh). Versions pinned in
# scripts/console/requirements.txt (lizard unpinned). Needs Debian's python3-venv.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $(dpkg-query -W -f='${db:Status-Abbrev}' python3-venv 2>/dev/null) != ii* ]]; then
  SUDO=; ((EUID == 0)) || SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -qq install -y --no-install-recommends python3-venv
fi
mkdir -p build
if [[ ! -x build/venv/bin/python ]] || ! build/venv/bin/python -c 'import cantools, lcm, aiohttp, selenium, lizard' 2>/dev/null; then
  [[ -x build/venv/bin/python ]] || /usr/bin/python3 -m venv build/venv
  build/venv/bin/pip install -q cantools lcm lizard -r scripts/console/requirements.txt
fi
