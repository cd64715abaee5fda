#!/usr/bin/env bash
# `caslayout relations ...` end to end on the small real-room fixtures: extract
# writes valid records, stats prints the entropy table, graph + check gives 100%
# self-compliance, and bad graphs fail with exit 2 and a located message.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
rooms="$src/tests/fixtures/relation/livingroom_rooms.json"
cfg="$src/configs/relations/livingroom.json"

out="$("$bin" relations extract "$rooms" --config "$cfg" --out "$tmp/rel.json" 2>/dev/null)" || fail "extract exits 0"
grep -q "^extracted 3 rooms" <<<"$out" || fail "extract reports 3 rooms: $out"
[[ -s "$tmp/rel.json" && ! -e "$tmp/rel.json.tmp" ]] || fail "extract writes the file atomically"
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['format']=='caslayout-relations' and len(d['rooms'])==3" \
  "$tmp/rel.json" || fail "records file is valid JSON with 3 rooms"
"$bin" relations extract "$rooms" --config "$cfg" --graph dense --out "$tmp/dense.json" >/dev/null 2>&1 || fail "dense extract"
[[ $(stat -c %s "$tmp/dense.json") -gt $(stat -c %s "$tmp/rel.json") ]] || fail "dense file larger than sparse"

# The default config is found from the working directory.
(cd "$src" && "$bin" relations stats "$rooms" >"$tmp/stats.txt" 2>/dev/null) || fail "stats exits 0"
grep -q "^  direction " "$tmp/stats.txt" || fail "stats prints the direction entropy row"
grep -q "door_window_distance" "$tmp/stats.txt" || fail "stats prints the door/window row"
grep -q "dining chairs facing a table" "$tmp/stats.txt" || fail "stats runs the frame checks"

# Every object turned by 180 degrees: the chairs face away from the tables, so the
# frame checks fail; that is bad input (exit 2, naming the rooms), not exit 1.
python3 -c "import json,math,sys; d=json.load(open(sys.argv[1]))
for r in d['rooms']:
    for o in r['objects']: o['angle'] += math.pi
json.dump(d, open(sys.argv[2], 'w'))" "$rooms" "$tmp/turned.json"
(cd "$src" && "$bin" relations stats "$tmp/turned.json" >/dev/null 2>"$tmp/turned.err"); rc=$?
[[ $rc -eq 2 ]] || fail "stats with failed frame checks exits 2 (got $rc)"
grep -q "turned.json" "$tmp/turned.err" || fail "the frame-check error names the rooms: $(cat "$tmp/turned.err")"

uid="0a8d471a-2587-458a-9214-586e003e9cf9_LivingDiningRoom-4017"
"$bin" relations graph "$rooms" --uid "$uid" --config "$cfg" --out "$tmp/g.json" >/dev/null || fail "graph exits 0"
grep -q '"object_list"' "$tmp/g.json" || fail "graph JSON has object_list"
grep -q '"element_list"' "$tmp/g.json" || fail "graph JSON has element_list"
out="$("$bin" relations check "$tmp/g.json" --room "$rooms" --uid "$uid" --config "$cfg" 2>&1)" || fail "check exits 0"
grep -qE "^  all +100.0%" <<<"$out" || fail "self-compliance is 100%: $out"
"$bin" relations graph "$rooms" --config "$cfg" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "graph of a multi-room file without --uid exits 2"

# A wrong value: exit 2, message names the file and JSON pointer.
sed 's/"front"/"ahead"/' "$tmp/g.json" >"$tmp/bad.json"
out="$("$bin" relations check "$tmp/bad.json" --room "$rooms" --uid "$uid" --config "$cfg" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "bad value exits 2 (got $rc)"
grep -q "bad.json: /relationships/direction/" <<<"$out" || fail "bad value located: $out"
# An edge the sparse rule would not produce: a warning, not an error.
python3 - "$tmp/g.json" "$tmp/warn.json" <<'EOF'
import json, sys
g = json.load(open(sys.argv[1]))
objs = g["object_list"]
lamp = next(o for o in objs if "lamp" in o)
other = next(o for o in objs if "lamp" not in o)
g["relationships"]["distance"].append([lamp, other, "distant"])
json.dump(g, open(sys.argv[2], "w"))
EOF
out="$("$bin" relations check "$tmp/warn.json" --room "$rooms" --uid "$uid" --config "$cfg" 2>&1)" || fail "warned graph exits 0"
grep -q "warning: .*sparse rule" <<<"$out" || fail "sparsity warning printed: $out"
# --edges lists the edges a layout does not meet: one direction value changed in
# the room's own graph is the one edge listed, with the value the room has.
read -r subj ref new old < <(python3 - "$tmp/g.json" "$tmp/one_off.json" <<'EOF'
import json, sys
g = json.load(open(sys.argv[1]))
e = g["relationships"]["direction"][0]
old = e[2]
e[2] = "behind" if old != "behind" else "front"
json.dump(g, open(sys.argv[2], "w"))
print(e[0], e[1], e[2], old)
EOF
)
out="$("$bin" relations check "$tmp/one_off.json" --room "$rooms" --uid "$uid" --config "$cfg" --edges 2>&1)" || fail "check --edges exits 0"
[[ $(grep -c -- "^  .* -> " <<<"$out") -eq 1 ]] || fail "--edges lists exactly the changed edge: $out"
grep -q -- "^  $subj -> $ref: direction $new, has $old$" <<<"$out" || fail "--edges names the edge and both values: $out"
out="$("$bin" relations check "$tmp/one_off.json" --room "$rooms" --uid "$uid" --config "$cfg" 2>&1)"
grep -q -- "^  .* -> " <<<"$out" && fail "without --edges no edge is listed: $out"
"$bin" relations stats "$tmp/nonexistent" --config "$cfg" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "missing input exits 2"
echo "ok"
