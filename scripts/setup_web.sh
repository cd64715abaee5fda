#!/usr/bin/env bash
# Set-up of the page of `caslayout serve` and of its browser test: installs the Debian
# packages that are missing (nodejs, npm, chromium; with sudo when not root), then the
# npm packages of web/package-lock.json into web/node_modules (three.js for the page,
# playwright-core for tests/browser). Nothing is fetched at run time: the page loads
# three.js from web/node_modules through the server, so it works offline.
# Usage: scripts/setup_web.sh [--no-chromium]   (the page alone needs no Chromium)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
pkgs=(nodejs npm chromium)
[[ "${1:-}" == "--no-chromium" ]] && pkgs=(nodejs npm)
missing=()
for p in "${pkgs[@]}"; do
  # nodejs from another repository may bundle npm: count a working command as installed.
  if [[ "$p" == npm ]] && command -v npm >/dev/null; then continue; fi
  if [[ "$p" == nodejs ]] && command -v node >/dev/null; then continue; fi
  if [[ "$p" == chromium ]] && command -v chromium >/dev/null; then continue; fi
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup_web: installing ${missing[*]}"
  sudo_cmd=""
  [[ $(id -u) -ne 0 ]] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
cd "$root/web"
if [[ -f node_modules/three/build/three.module.js && -d node_modules/playwright-core &&
      node_modules/.package-lock.json -nt package-lock.json ]]; then
  echo "setup_web: web/node_modules is up to date"
else
  npm ci --no-audit --no-fund
fi
echo "setup_web: three $(node -p "require('./node_modules/three/package.json').version"), playwright-core $(node -p "require('./node_modules/playwright-core/package.json').version")"
