#!/usr/bin/env bash
# The shipped model sets (models/<room>/, docs/training.md "Shipped models"):
# each loads and runs one full denoising pass of every stage (type -> property
# -> relation_latent -> box, DDIM 10 steps) on two test rooms of the samples;
# the outputs are rooms with furniture. `train export` refuses an unfinished run.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

for room in bedroom livingroom diningroom; do
  dir="$src/models/$room"
  for stage in type property cotrain relation_latent; do
    [[ -f "$dir/$stage/model.ckpt" ]] || fail "models/$room/$stage/model.ckpt is shipped"
  done
  "$bin" sample generate --models "$dir" --room "$src/samples/ssr3dfront/$room" --split test --limit 2 --n 1 \
      --sampler ddim --steps 10 --format room --mesh none --no-png --no-contact-sheet --threads 1 \
      --out "$tmp/$room" 2>"$tmp/$room.err"; rc=$?
  [[ $rc -eq 0 ]] || { cat "$tmp/$room.err"; fail "$room: sample generate exits 0 (got $rc)"; }
  n=$(find "$tmp/$room" -name '*.json' | wc -l)
  [[ $n -ge 2 ]] || fail "$room: two sampled rooms written (found $n JSON files)"
  f=$(find "$tmp/$room" -name '*.json' | sort | head -1)
  grep -q '"label"' "$f" || fail "$room: the sampled room has furniture ($f)"
done

# An unfinished run is not exported.
mkdir -p "$tmp/run/type"
"$bin" train export --from "$tmp/run" --to "$tmp/out" 2>"$tmp/x.err"; rc=$?
[[ $rc -eq 2 ]] || fail "train export of an empty run exits 2 (got $rc)"
grep -q "model.ckpt" "$tmp/x.err" || fail "the message names model.ckpt"
echo "ok"
