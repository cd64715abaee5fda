#!/usr/bin/env bash
# `caslayout data import|inspect|stats|render` on the embedded samples: the
# import summary line, the ATISS filter, clean exit-2 errors on damaged input
# and no half-written outputs.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
s="$src/samples/ssr3dfront/bedroom"

out="$("$bin" data import "$s" --out "$tmp/bed" 2>/dev/null)" || fail "import of the sample tree"
[[ "$(tail -n 1 <<<"$out")" == "imported 100 rooms (0 skipped)" ]] || fail "import summary line: $(tail -n 1 <<<"$out")"
[[ -f "$tmp/bed/bedroom_train.json" && -f "$tmp/bed/bedroom_test.json" ]] || fail "one file per split"

n_pass=$(grep -c . "$s/strict_filter_pass.txt")
out="$("$bin" data import "$s" --filter atiss --format jsonl --out "$tmp/atiss" 2>/dev/null)" || fail "filtered import"
[[ "$(tail -n 1 <<<"$out")" == "imported $n_pass rooms (0 skipped)" ]] || fail "--filter atiss keeps $n_pass rooms"
[[ "$(cat "$tmp"/atiss/*.jsonl | wc -l)" -eq "$n_pass" ]] || fail "jsonl has one room per line"

# Canonical JSON reads back; stats and inspect run on it.
"$bin" data inspect "$tmp/bed" > "$tmp/inspect.txt" || fail "inspect of the imported rooms"
grep -q "rooms: 100" "$tmp/inspect.txt" || fail "inspect counts rooms"
"$bin" data stats "$tmp/bed" --out "$tmp/stats.json" > /dev/null || fail "stats"
grep -q '"count_furniture"' "$tmp/stats.json" || fail "stats json keys"

# A damaged room: skipped by default (and named), fatal with --strict, nothing written.
mkdir -p "$tmp/tree"
cp -r "$s"/0* "$tmp/tree/" 2>/dev/null
cp "$s/bedroom_threed_front_splits.csv" "$tmp/tree/"
n=$(ls -d "$tmp"/tree/*/ | wc -l)
victim=$(ls -d "$tmp"/tree/*/ | head -n 1)
head -c 500 "$victim/boxes.npz" > "$tmp/cut.npz" && mv "$tmp/cut.npz" "$victim/boxes.npz"
out="$("$bin" data import "$tmp/tree" --out "$tmp/skip" 2>/dev/null)" || fail "import with a bad room still succeeds"
[[ "$(tail -n 1 <<<"$out")" == "imported $((n - 1)) rooms (1 skipped)" ]] || fail "skip count: $(tail -n 1 <<<"$out")"
grep -q "boxes.npz" <<<"$out" || fail "the skipped file is named"
err="$("$bin" data import "$tmp/tree" --strict --out "$tmp/strict" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "--strict exits 2 (got $rc)"
grep -q "truncated" <<<"$err" || fail "--strict names the problem: $err"
[[ -z "$(ls -A "$tmp/strict" 2>/dev/null)" ]] || fail "--strict leaves no output files"

# Malformed JSON: exit 2 with file:line:col.
printf '{"format": "caslayout-rooms",\n "rooms": [}\n' > "$tmp/bad.json"
err="$("$bin" data inspect "$tmp/bad.json" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "malformed JSON exits 2 (got $rc)"
grep -q "bad.json:2:" <<<"$err" || fail "malformed JSON names line 2: $err"

# Render one room of a raw house, with doors and windows.
r="$src/samples/3dfront_raw"
"$bin" data render "$r/houses/1d481334-3f7f-4a41-8d8c-8c6e05a9ac10.json" --models-csv "$r/Models.csv" \
  --categories-csv "$r/ModelCategoryMapping.csv" --index 0 --out "$tmp/room.png" > "$tmp/render.txt" || fail "render"
[[ -s "$tmp/room.png" ]] || fail "render wrote a PNG"
grep -q "doors" "$tmp/render.txt" || fail "render summary"
"$bin" data import "$s" 2>/dev/null; [[ $? -eq 2 ]] || fail "import without --out exits 2"
echo "ok"
