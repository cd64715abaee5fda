#!/usr/bin/env bash
# The browser test of `caslayout serve` (ctest label "browser"): starts the server on a
# free port of 127.0.0.1 with the shipped bedroom models, drives the page with headless
# Chromium through playwright-core (tests/browser/page_test.mjs), saves screenshots.
# Usage: tests/browser/run.sh BIN SOURCE_DIR [OUT_DIR]
# Exit 77 (ctest: skipped) with a message when Chromium or the npm packages are missing:
# scripts/setup_web.sh installs both.
set -uo pipefail
bin="$1"
src="$2"
out="${3:-$src/build/browser_test}"
chromium="${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}"
if [[ -z "$chromium" ]]; then
  echo "browser test skipped: Chromium not found (apt-get install chromium, or scripts/setup_web.sh)"
  exit 77
fi
if ! command -v node >/dev/null; then
  echo "browser test skipped: node not found (scripts/setup_web.sh installs nodejs and npm)"
  exit 77
fi
if [[ ! -d "$src/web/node_modules/playwright-core" || ! -f "$src/web/node_modules/three/build/three.module.js" ]]; then
  echo "browser test skipped: web/node_modules lacks three or playwright-core (run scripts/setup_web.sh)"
  exit 77
fi
mkdir -p "$out"
rm -f "$out"/*.png "$out"/download.*
port_file="$out/port"
rm -f "$port_file"
"$bin" serve --models "$src/models/bedroom" --rooms "$src/samples/ssr3dfront/bedroom" --split test \
  --rooms-limit 3 --port 0 --port-file "$port_file" --web "$src/web" --quiet >"$out/server.log" 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null; wait "$server" 2>/dev/null' EXIT
for _ in $(seq 1 300); do
  [[ -s "$port_file" ]] && break
  if ! kill -0 "$server" 2>/dev/null; then
    echo "browser test: the server did not start:"
    cat "$out/server.log"
    exit 1
  fi
  sleep 0.1
done
if [[ ! -s "$port_file" ]]; then
  echo "browser test: the server did not report its port in 30 s"
  cat "$out/server.log"
  exit 1
fi
port="$(cat "$port_file")"
CHROMIUM="$chromium" node "$src/tests/browser/page_test.mjs" "http://127.0.0.1:$port/" "$out"
rc=$?
if [[ $rc -ne 0 ]]; then
  echo "--- server log ---"
  tail -20 "$out/server.log"
fi
exit $rc
