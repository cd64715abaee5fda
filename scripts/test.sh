#!/usr/bin/env bash
# The README's test command: set up, build, and run the fast test suite
# (ctest label "fast"). Slow checks: scripts/test.sh -L slow
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
label=(-L fast)
[[ $# -gt 0 ]] && label=("$@")
ctest --test-dir "$root/build" "${label[@]}" --output-on-failure -j 2
