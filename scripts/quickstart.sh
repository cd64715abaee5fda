#!/usr/bin/env bash
# The README's main-job command: set up and build (scripts/setup.sh), then run
# the op benchmark so a new machine shows at once what the framework reaches.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/build/caslayout" bench ops "$@"
