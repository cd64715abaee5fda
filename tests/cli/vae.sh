#!/usr/bin/env bash
# `caslayout vae fit | eval` end to end on the embedded bedroom samples with a
# tiny network: fit writes a checkpoint atomically and prints the accuracy
# table, eval reads it back (text and JSON), bad input exits 2.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
rooms="$src/samples/ssr3dfront/bedroom"
rel="$src/configs/relations/bedroom.json"
tiny=(--d-model 16 --heads 2 --enc-blocks 1 --dec-blocks 1 --ffn-hidden 32 --slot-code-dim 8 --batch 8 --threads 1)

out="$("$bin" vae fit "$rooms" --relations "$rel" --steps 4 --log-every 2 --eval-every 0 "${tiny[@]}" \
  --out "$tmp/v.ckpt" 2>"$tmp/fit.err")" || fail "fit exits 0: $(cat "$tmp/fit.err")"
[[ -s "$tmp/v.ckpt" && ! -e "$tmp/v.ckpt.tmp" ]] || fail "fit writes the checkpoint atomically"
grep -q "^trained 4 steps" <<<"$out" || fail "fit reports its steps: $out"
grep -qE "^arch_distance +[0-9]+ " <<<"$out" || fail "fit prints the per-category table: $out"
grep -q "vae: step 2/4  loss_rel_ce" "$tmp/fit.err" || fail "fit prints progress lines"

out="$("$bin" vae eval "$rooms" --checkpoint "$tmp/v.ckpt" --relations "$rel" --split test --json "$tmp/acc.json" \
  --threads 1 2>/dev/null)" || fail "eval exits 0"
grep -qE "^all +[0-9]+ +[0-9.]+%" <<<"$out" || fail "eval prints the pooled row: $out"
grep -q "graphs reconstructed exactly" <<<"$out" || fail "eval prints the exact-graph count"
python3 - "$tmp/acc.json" <<'EOF' || fail "eval JSON holds five categories with accuracies in [0, 1]"
import json, sys
d = json.load(open(sys.argv[1]))
assert set(d["categories"]) == {"direction", "distance", "alignment", "symmetry", "arch_distance"}
assert all(0 <= c["pair_accuracy"] <= 1 and 0 <= c["edge_accuracy"] <= 1 for c in d["categories"].values())
assert d["split"] == "test" and d["rooms"] > 0
EOF

"$bin" vae eval "$rooms" --relations "$rel" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "eval without --checkpoint exits 2"
"$bin" vae eval "$rooms" --checkpoint "$tmp/missing.ckpt" --relations "$rel" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "eval of a missing checkpoint exits 2"
head -c 300 "$tmp/v.ckpt" >"$tmp/cut.ckpt"
out="$("$bin" vae eval "$rooms" --checkpoint "$tmp/cut.ckpt" --relations "$rel" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "eval of a truncated checkpoint exits 2 (got $rc)"
grep -q "cut.ckpt" <<<"$out" || fail "the error names the file: $out"
"$bin" vae fit "$rooms" --relations "$rel" --steps 0 --out "$tmp/x.ckpt" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "fit with --steps 0 exits 2"
"$bin" vae fit "$rooms" --relations "$rel" --steps 2 --heads 3 --out "$tmp/x.ckpt" >/dev/null 2>&1
[[ $? -eq 2 ]] || fail "fit with heads not dividing d_model exits 2"
[[ ! -e "$tmp/x.ckpt" ]] || fail "failed fits write nothing"
echo "ok"
