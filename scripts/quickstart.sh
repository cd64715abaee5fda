#!/usr/bin/env bash
# The README's main-job command: set up and build (scripts/setup.sh), then sample
# layouts with the shipped CPU-size models (models/<room>/) for bundled floor plans
# of the test split (samples/ssr3dfront/<room>): JSON, PNG and OBJ per sample and a
# contact sheet per room type, in out/<room>/.
#   scripts/quickstart.sh [ROOM ...]      (default: every room type with a shipped model set)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SETUP_TARGET=caslayout "$root/scripts/setup.sh"
bin="$root/build/caslayout"

rooms=("$@")
if [[ ${#rooms[@]} -eq 0 ]]; then
  for d in "$root"/models/*/; do
    [[ -f "$d/type/model.ckpt" ]] && rooms+=("$(basename "$d")")
  done
fi
if [[ ${#rooms[@]} -eq 0 ]]; then
  echo "quickstart: no model set under $root/models (expected models/<room>/type/model.ckpt ...)" >&2
  exit 2
fi

for room in "${rooms[@]}"; do
  models="$root/models/$room"
  [[ -d "$models" ]] || { echo "quickstart: no model set $models" >&2; exit 2; }
  echo "== $room: up to 8 floor plans of the bundled test split, 2 samples each (UniPC, 15 steps)"
  "$bin" sample generate --models "$models" --room "$root/samples/ssr3dfront/$room" --split test \
    --limit 8 --n 2 --sampler unipc --steps 15 --seed 1 --out "$root/out/$room"
done
echo "quickstart: done. Open out/<room>/contact_sheet.png; every sample also has a .json and an .obj."
