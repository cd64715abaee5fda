#!/usr/bin/env bash
# `caslayout sample ...` end to end on the tiny shipped model set: every task writes
# its samples; bad inputs exit 2 with the file/field named and write nothing.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
models="$src/tests/fixtures/infer/tiny_set"
rooms="$src/samples/ssr3dfront/bedroom"
opts=(--steps 5 --threads 1 --mesh none)
common=(--models "$models" "${opts[@]}")

"$bin" sample generate --help >"$tmp/help" || fail "generate --help exits 0"
grep -q -- "--sampler" "$tmp/help" || fail "--help lists --sampler"
for t in rearrange complete graph edit; do "$bin" sample $t --help >/dev/null || fail "$t --help exits 0"; done

# generate: 2 rooms x 2 samples; uids <room>#<k> as file names <room>_<k>.
"$bin" sample generate "${common[@]}" --room "$rooms" --split test --limit 2 --n 2 --out "$tmp/gen" 2>"$tmp/err"; rc=$?
[[ $rc -eq 0 ]] || { cat "$tmp/err"; fail "generate exits 0 (got $rc)"; }
[[ $(ls "$tmp/gen"/*_0.json "$tmp/gen"/*_1.json 2>/dev/null | wc -l) -eq 4 ]] || { ls "$tmp/gen"; fail "4 sample JSON files"; }
grep -q "stage type" "$tmp/err" || fail "time per stage on stderr"
grep -q "stage box" "$tmp/err" || fail "box stage timed"
grep -q '"caslayout-room"' "$(ls "$tmp/gen"/*_0.json | head -1)" || fail "canonical room JSON"

# --spacing reaches the sampler (its description on stderr).
"$bin" sample generate "${common[@]}" --no-floor-plan --spacing karras --out "$tmp/karras" 2>"$tmp/err" \
  || { cat "$tmp/err"; fail "generate --spacing karras"; }
grep -q "5 steps, karras" "$tmp/err" || { cat "$tmp/err"; fail "--spacing karras is used"; }

# No floor plan, every sampler.
for s in ddpm ddim dpmpp2m dpmpp3m unipc; do
  "$bin" sample generate "${common[@]}" --no-floor-plan --sampler $s --steps 6 --out "$tmp/nfp_$s" 2>"$tmp/err" \
    || { cat "$tmp/err"; fail "generate --no-floor-plan --sampler $s"; }
done

# A polygon floor plan with a door.
cat >"$tmp/plan.json" <<'EOF'
{"format": "caslayout-floor-plan", "uid": "studio", "polygon": [[-2, -1.5], [2, -1.5], [2, 1.5], [-2, 1.5]],
 "doors": [{"from": [-0.5, 1.5], "to": [0.4, 1.5]}]}
EOF
"$bin" sample generate "${common[@]}" --room "$tmp/plan.json" --out "$tmp/plan" 2>"$tmp/err" || { cat "$tmp/err"; fail "polygon plan"; }
[[ -f "$tmp/plan/studio_0.json" ]] || fail "writes studio_0.json"

# rearrange / complete / graph / edit on real rooms.
"$bin" sample rearrange "${common[@]}" --room "$rooms" --split test --limit 2 --out "$tmp/rea" 2>"$tmp/err" \
  || { cat "$tmp/err"; fail "rearrange"; }
grep -q "stage relation_latent" "$tmp/err" || fail "rearrange runs relation_latent"
grep -q "stage type" "$tmp/err" && fail "rearrange does not run the type stage"
"$bin" sample complete "${common[@]}" --room "$rooms" --split test --limit 2 --keep-objects 2 --out "$tmp/com" 2>"$tmp/err" \
  || { cat "$tmp/err"; fail "complete"; }
"$bin" sample graph "${common[@]}" --room "$rooms" --split test --limit 2 --graph-from-room --out "$tmp/gra" \
  --compliance-json "$tmp/comp.json" 2>"$tmp/err" || { cat "$tmp/err"; fail "graph --graph-from-room"; }
grep -q "compliance" "$tmp/err" || fail "graph prints compliance"
grep -q '"direction"' "$tmp/comp.json" || fail "compliance JSON per category"
"$bin" sample edit "${common[@]}" --room "$rooms" --split test --limit 1 --keep all=type,size --out "$tmp/edi" 2>"$tmp/err" \
  || { cat "$tmp/err"; fail "edit"; }
# The box stage alone on real objects: the room's graph and sizes; no type stage, sizes kept (checked below).
"$bin" sample graph "${common[@]}" --room "$rooms" --split test --limit 2 --graph-from-room --room-sizes --no-complete \
  --out "$tmp/grs" 2>"$tmp/err" || { cat "$tmp/err"; fail "graph --room-sizes"; }
grep -q "stage type" "$tmp/err" && fail "graph --room-sizes does not run the type stage"
"$bin" sample graph "${common[@]}" --room "$rooms" --graph "$tmp/plan.json" --room-sizes --out "$tmp/x" >/dev/null 2>"$tmp/err"; rc=$?
[[ $rc -eq 2 ]] || fail "--room-sizes without --graph-from-room exits 2 (got $rc)"
grep -q -- "--room-sizes needs --graph-from-room" "$tmp/err" || { cat "$tmp/err"; fail "names --room-sizes"; }

# sample check: the runs above keep what their tasks keep; a sample whose kept size
# was edited, or that is missing, fails with exit 1 and is named.
chk=(--models "$models" --room "$rooms" --split test)
"$bin" sample check --help >/dev/null || fail "check --help exits 0"
"$bin" sample check --task rearrange "${chk[@]}" --limit 2 --samples "$tmp/rea" >"$tmp/chk" 2>&1 \
  || { cat "$tmp/chk"; fail "check rearrange holds"; }
grep -q "all invariants hold" "$tmp/chk" || fail "check prints the verdict"
"$bin" sample check --task complete "${chk[@]}" --limit 2 --keep-objects 2 --samples "$tmp/com" >"$tmp/chk" 2>&1 \
  || { cat "$tmp/chk"; fail "check complete holds"; }
"$bin" sample check --task graph "${chk[@]}" --limit 2 --graph-from-room --samples "$tmp/gra" >"$tmp/chk" 2>&1 \
  || { cat "$tmp/chk"; fail "check graph holds"; }
"$bin" sample check --task edit "${chk[@]}" --limit 1 --keep all=type,size --samples "$tmp/edi" >"$tmp/chk" 2>&1 \
  || { cat "$tmp/chk"; fail "check edit holds"; }
"$bin" sample check --task graph "${chk[@]}" --limit 2 --graph-from-room --room-sizes --no-complete --samples "$tmp/grs" \
  >"$tmp/chk" 2>&1 || { cat "$tmp/chk"; fail "check graph --room-sizes holds (sizes kept)"; }
"$bin" sample check --task graph "${chk[@]}" --limit 2 --graph "$tmp/plan.json" --room-sizes --samples "$tmp/grs" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "check --room-sizes without --graph-from-room exits 2"
"$bin" sample check --task generate "${chk[@]}" --limit 2 --n 2 --samples "$tmp/gen" >"$tmp/chk" 2>&1 \
  || { cat "$tmp/chk"; fail "check generate holds"; }
# The edit kept sizes, so checking it as a rearrangement of the same room holds too;
# one half extent changed in the file breaks it.
f="$(ls "$tmp/edi"/*.json | head -1)"
# The first value after the first "half_size" inside "objects" (the file is indented JSON).
awk '/"objects"/ {o = 1} o && !d && h {sub(/-?[0-9][0-9.eE+-]*/, "0.123456"); d = 1} o && /"half_size"/ {h = 1} {print}' \
  "$f" >"$f.tmp" && mv "$f.tmp" "$f"
grep -q "0.123456" "$f" || fail "the test edited a size"
"$bin" sample check --task edit "${chk[@]}" --limit 1 --keep all=type,size --samples "$tmp/edi" >"$tmp/chk" 2>&1; rc=$?
[[ $rc -eq 1 ]] || { cat "$tmp/chk"; fail "check of an edited size exits 1 (got $rc)"; }
grep -q "size kept" "$tmp/chk" || { cat "$tmp/chk"; fail "check names the kept size"; }
rm "$(ls "$tmp/rea"/*.json | head -1)"
"$bin" sample check --task rearrange "${chk[@]}" --limit 2 --samples "$tmp/rea" >"$tmp/chk" 2>&1; rc=$?
[[ $rc -eq 1 ]] || { cat "$tmp/chk"; fail "check of a missing sample exits 1 (got $rc)"; }
grep -q "no sample written" "$tmp/chk" || { cat "$tmp/chk"; fail "check names the missing sample"; }
"$bin" sample check --task rearrange --models "$models" --room "$rooms" --samples "$tmp/nowhere" >"$tmp/chk" 2>&1; rc=$?
[[ $rc -eq 2 ]] || { cat "$tmp/chk"; fail "check of a missing folder exits 2 (got $rc)"; }

# Bad inputs: exit 2, the culprit named, nothing written.
expect_bad() {  # expect_bad NAME PATTERN ARGS...
  local name="$1" pat="$2"; shift 2
  out="$("$bin" "$@" --out "$tmp/bad_$name" 2>&1)"; rc=$?
  [[ $rc -eq 2 ]] || { echo "$out"; fail "$name exits 2 (got $rc)"; }
  grep -q -- "$pat" <<<"$out" || { echo "$out"; fail "$name names $pat"; }
  [[ ! -e "$tmp/bad_$name" ]] || fail "$name writes nothing"
}
mkdir -p "$tmp/broken"
cp -r "$models"/* "$tmp/broken/"
rm "$tmp/broken/type/model.ckpt"
expect_bad missing_model "type/model.ckpt" sample generate "${opts[@]}" --models "$tmp/broken" --no-floor-plan
mkdir -p "$tmp/wrong"
cp -r "$models"/* "$tmp/wrong/"
cp "$models/property/model.ckpt" "$tmp/wrong/type/model.ckpt"
expect_bad wrong_stage "type/model.ckpt" sample generate "${opts[@]}" --models "$tmp/wrong" --no-floor-plan
echo '{"object_list": ["throne_1"], "relationships": {}}' >"$tmp/g.json"
expect_bad unknown_class "throne" sample graph "${common[@]}" --no-floor-plan --graph "$tmp/g.json"
echo '{"polygon": [[0, 0], [1, 0]]}' >"$tmp/two.json"
expect_bad polygon "at least 3 points" sample generate "${common[@]}" --room "$tmp/two.json"
expect_bad sampler "--sampler" sample generate "${common[@]}" --no-floor-plan --sampler euler
expect_bad spacing "--spacing" sample generate "${common[@]}" --no-floor-plan --spacing uniform
expect_bad spacing_kind "karras spacing is only for dpm++ and unipc" sample generate "${common[@]}" --no-floor-plan --sampler ddpm --spacing karras
expect_bad layout_guidance "--layout-guidance" sample generate "${common[@]}" --no-floor-plan --layout-guidance -1
expect_bad restarts "--refine-restarts" sample graph "${common[@]}" --no-floor-plan --graph "$tmp/g.json" --refine-restarts 0
expect_bad no_models "--models" sample generate --no-floor-plan
expect_bad no_room "--room" sample rearrange --models "$models"
echo "ok"
