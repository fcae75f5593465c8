#!/usr/bin/env bash
# Idempotent: the console page's browser assets (uPlot), from the npm registry, pinned with their
# integrity hash by scripts/console/web/package-lock.json, into build/console_web/node_modules
# (served by svoc-console itself; the page loads nothing from elsewhere). Needs npm (Debian's npm
# package when no npm is on PATH).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v npm >/dev/null; then
  SUDO=; ((EUID == 0)) || SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 -qq install -y --no-install-recommends npm
fi
dst=build/console_web
if [[ -f $dst/node_modules/uplot/dist/uPlot.iife.min.js ]] && cmp -s scripts/console/web/package-lock.json $dst/package-lock.json; then
  exit 0
fi
mkdir -p "$dst"
cp scripts/console/web/package.json scripts/console/web/package-lock.json "$dst/"
(cd "$dst" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error)
test -f "$dst/node_modules/uplot/dist/uPlot.iife.min.js"
