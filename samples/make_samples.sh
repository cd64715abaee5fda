#!/usr/bin/env bash
# Rebuilds samples/ from the shared 3D-FRONT-derived data (read-only source):
#   samples/make_samples.sh /path/to/shared/data
# Picks every k-th room (sorted by scene uid) of each ATISS tree, copies the
# room folders unchanged, and cuts the split CSV, room_manifest.csv and
# strict_filter_pass.txt down to the picked rooms; dataset_stats.txt is then
# recomputed for the subset by `caslayout data stats`. Two raw houses are copied
# with the Models.csv / ModelCategoryMapping.csv rows of the models they use.
set -euo pipefail
src="${1:?usage: make_samples.sh SHARED_DATA_DIR [CASLAYOUT_BINARY]}"
bin="${2:-$(dirname "$0")/../build/caslayout}"
out="$(cd "$(dirname "$0")" && pwd)"
pick() {  # tree step count
  local tree=$1 step=$2 count=$3
  local dst="$out/ssr3dfront/$tree"
  rm -rf "$dst" && mkdir -p "$dst"
  local rooms
  rooms=$(cd "$src/ssr3dfront/$tree" && ls -d *_*/ | sed 's#/$##' | awk -v s="$step" 'NR % s == 1' | head -n "$count")
  for r in $rooms; do cp -r "$src/ssr3dfront/$tree/$r" "$dst/"; done
  local csv
  csv=$(cd "$src/ssr3dfront/$tree" && ls *_threed_front_splits.csv)
  : > "$dst/$csv"
  head -n 1 "$src/ssr3dfront/$tree/room_manifest.csv" > "$dst/room_manifest.csv"
  : > "$dst/strict_filter_pass.txt"
  for r in $rooms; do
    local id="${r#*_}"
    grep -m1 "^$id," "$src/ssr3dfront/$tree/$csv" >> "$dst/$csv.tmp" || true
    grep -m1 "^$r," "$src/ssr3dfront/$tree/room_manifest.csv" >> "$dst/room_manifest.csv"
    grep -x "$r" "$src/ssr3dfront/$tree/strict_filter_pass.txt" >> "$dst/strict_filter_pass.txt" || true
  done
  sort -u "$dst/$csv.tmp" > "$dst/$csv" && rm "$dst/$csv.tmp"
  # ATISS needs class_labels from dataset_stats.txt; take the list from the full tree first.
  cp "$src/ssr3dfront/$tree/dataset_stats.txt" "$dst/dataset_stats.txt"
  "$bin" data stats "$dst" --out "$dst/dataset_stats.txt" > /dev/null
}
pick bedroom 9 100
pick livingroom 13 50
pick diningroom 11 50
raw="$out/3dfront_raw"
rm -rf "$raw" && mkdir -p "$raw/houses"
for h in 1d481334-3f7f-4a41-8d8c-8c6e05a9ac10 a19c3666-b50b-4d99-971a-224cae36d72e; do
  cp "$src/3dfront_raw/houses/$h.json" "$raw/houses/"
done
jids=$(grep -oh '"jid": *"[^"]*"' "$raw"/houses/*.json | sed 's/.*"\([^"]*\)"$/\1/' | sort -u)
head -n 1 "$src/3dfront_raw/Models.csv" > "$raw/Models.csv"
head -n 1 "$src/3dfront_raw/ModelCategoryMapping.csv" > "$raw/ModelCategoryMapping.csv"
for j in $jids; do
  [[ -z "$j" ]] && continue
  grep -m1 "^$j," "$src/3dfront_raw/Models.csv" >> "$raw/Models.csv" || true
  grep -m1 "^[0-9]*,$j," "$src/3dfront_raw/ModelCategoryMapping.csv" >> "$raw/ModelCategoryMapping.csv" || true
done
echo "samples rebuilt in $out"
