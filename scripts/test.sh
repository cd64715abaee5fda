#!/usr/bin/env bash
# The README's test command: set up, build, and run the fast test suite
# (ctest label "fast"). Slow checks: scripts/test.sh -L slow
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
label=(-L fast)
[[ $# -gt 0 ]] && label=("$@")
ctest --test-dir "$root/build" "${label[@]}" --output-on-failure -j 2
if [[ $# -eq 0 ]]; then
  if command -v chromium >/dev/null && [[ -d "$root/web/node_modules/playwright-core" ]]; then
    echo "test: the page's browser test is not in the fast suite: scripts/test.sh -L browser"
  else
    echo "test: browser test skipped: Chromium or web/node_modules missing (run scripts/setup_web.sh, then scripts/test.sh -L browser)"
  fi
fi
