#!/usr/bin/env bash
# `caslayout train` end to end on the tiny fixture networks: a stage trains and
# writes its checkpoints, log and inference file; an existing run needs --resume;
# Ctrl-C checkpoints and exits 130; --resume continues; bad configs exit 2.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cfg="$src/tests/fixtures/train/tiny_train.json"

"$bin" train --config "$cfg" --stage type --out "$tmp/run" --threads 1 2>"$tmp/err1"; rc=$?
[[ $rc -eq 0 ]] || { cat "$tmp/err1"; fail "type stage exits 0 (got $rc)"; }
for f in model.ckpt log.jsonl step_00000030.ckpt; do [[ -f "$tmp/run/type/$f" ]] || fail "writes type/$f"; done
[[ $(grep -c '"split":"train"' "$tmp/run/type/log.jsonl") -eq 30 ]] || fail "one log line per step"
grep -q '"split":"val"' "$tmp/run/type/log.jsonl" || fail "validation lines in the log"
grep -q "it/s" "$tmp/err1" || fail "progress line with it/s"
grep -q "summary" "$tmp/err1" || fail "summary at the end"

# The same directory again without --resume is refused with a hint.
out="$("$bin" train --config "$cfg" --stage type --out "$tmp/run" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "existing run without --resume exits 2 (got $rc)"
grep -q -- "--resume" <<<"$out" || fail "the message suggests --resume"
# Completed + --resume: nothing to do.
"$bin" train --config "$cfg" --stage type --out "$tmp/run" --resume 2>"$tmp/err2" || fail "resume of a completed run"
grep -q "already complete" "$tmp/err2" || fail "says the stage is complete"

# Ctrl-C: a long run is interrupted, checkpoints and exits 130; --resume continues.
sed -e "s#\"tiny_model.json\"#\"$src/tests/fixtures/train/tiny_model.json\"#" \
    -e "s#\"../../../#\"$src/#g" -e 's#"type": {"steps": 30}#"type": {"steps": 1000000}#' "$cfg" >"$tmp/long.json"
"$bin" train --config "$tmp/long.json" --stage type --out "$tmp/long" --threads 1 2>"$tmp/err3" &
pid=$!
for _ in $(seq 1 300); do
  [[ -f "$tmp/long/type/log.jsonl" ]] && [[ $(grep -c train "$tmp/long/type/log.jsonl") -ge 5 ]] && break
  sleep 0.1
done
kill -INT "$pid"
wait "$pid"; rc=$?
[[ $rc -eq 130 ]] || { cat "$tmp/err3"; fail "Ctrl-C exits 130 (got $rc)"; }
ls "$tmp/long/type/"step_*.ckpt >/dev/null 2>&1 || fail "Ctrl-C writes a checkpoint"
grep -q "interrupted" "$tmp/err3" || fail "says it was interrupted"
# SIGTERM (kill, timeout): the same, from where Ctrl-C left it, after a few more steps.
lines=$(grep -c train "$tmp/long/type/log.jsonl")
before=$(ls "$tmp/long/type/"step_*.ckpt | tail -n 1)
"$bin" train --config "$tmp/long.json" --stage type --out "$tmp/long" --resume --threads 1 2>"$tmp/err3t" &
pid=$!
for _ in $(seq 1 300); do
  [[ $(grep -c train "$tmp/long/type/log.jsonl") -ge $((lines + 3)) ]] && break
  sleep 0.1
done
kill -TERM "$pid"
wait "$pid"; rc=$?
[[ $rc -eq 130 ]] || { cat "$tmp/err3t"; fail "SIGTERM exits 130 (got $rc)"; }
after=$(ls "$tmp/long/type/"step_*.ckpt | tail -n 1)
[[ "$after" != "$before" ]] || fail "SIGTERM writes a new checkpoint ($before)"
"$bin" train --config "$tmp/long.json" --stage type --out "$tmp/long" --resume --max-minutes 0.01 --threads 1 \
  2>"$tmp/err4"; rc=$?
[[ $rc -eq 0 ]] || { cat "$tmp/err4"; fail "resume with a time limit exits 0 (got $rc)"; }
grep -q "resumed from" "$tmp/err4" || fail "says where it resumed from"
grep -q "time limit" "$tmp/err4" || fail "says the time limit was reached"

# Bad input: missing config, unknown stage, unknown key.
"$bin" train 2>/dev/null; [[ $? -eq 2 ]] || fail "no --config exits 2"
out="$("$bin" train --config "$cfg" --stage boxes 2>&1)"; [[ $? -eq 2 ]] || fail "unknown stage exits 2"
grep -q "boxes" <<<"$out" || fail "unknown stage is named"
echo '{"room_type": "bedroom", "model": "x.json", "batch_sise": 3}' >"$tmp/bad.json"
out="$("$bin" train --config "$tmp/bad.json" 2>&1)"; [[ $? -eq 2 ]] || fail "bad config exits 2"
grep -q "batch_sise" <<<"$out" || fail "the bad key is named"

# Sampled validation: the finished type run logged sample lines; export --which best
# needs a best.ckpt, and --which names the values.
grep -q '"split":"sample"' "$tmp/run/type/log.jsonl" || fail "sample lines in the log"
grep -q '"split":"sample_reference"' "$tmp/run/type/log.jsonl" || fail "the real rooms' reference line"
out="$("$bin" train export --from "$tmp/run" --to "$tmp/exp" --which best 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "export --which best without a best.ckpt exits 2 (got $rc)"
grep -q "keep_best" <<<"$out" || fail "the message points at logging.keep_best: $out"
out="$("$bin" train export --from "$tmp/run" --to "$tmp/exp" --which newest 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "export --which newest exits 2 (got $rc)"
grep -q -- "--which" <<<"$out" || fail "the message names --which: $out"
sed -e "s#\"tiny_model.json\"#\"$src/tests/fixtures/train/tiny_model.json\"#" \
    -e "s#\"../../../#\"$src/#g" \
    -e 's#"progress_every": 10}#"progress_every": 10, "sample_every": 10, "keep_best": "tkl"}#' "$cfg" >"$tmp/best.json"
grep -q keep_best "$tmp/best.json" || fail "test set-up: keep_best config"
"$bin" train --config "$tmp/best.json" --stage type --out "$tmp/bestrun" --threads 1 2>"$tmp/err_best" || { cat "$tmp/err_best"; fail "keep_best run"; }
[[ -f "$tmp/bestrun/type/best.ckpt" ]] || fail "keep_best writes type/best.ckpt"
out="$("$bin" train export --from "$tmp/bestrun" --to "$tmp/exp" --which best 2>&1)" || fail "export --which best: $out"
grep -q "best tkl" <<<"$out" || fail "export says which score it took: $out"
grep -q "at step" <<<"$out" || fail "export says which step it took: $out"

# train score: the same metrics for one weights file; bad input exits 2.
out="$("$bin" train score --config "$cfg" --checkpoint "$tmp/run/type/model.ckpt" --rooms 3 --steps 3 2>&1)" \
  || fail "train score of the type stage: $out"
grep -q "^sampled .*tkl" <<<"$out" || fail "train score prints the sampled tkl: $out"
grep -q "^real .*objects_per_room" <<<"$out" || fail "train score prints the real rooms' values: $out"
grep -q "^sampled .*count_kl" <<<"$out" || fail "train score prints the sampled count_kl: $out"
"$bin" train score --config "$cfg" 2>/dev/null; [[ $? -eq 2 ]] || fail "train score without --checkpoint exits 2"
out="$("$bin" train score --config "$cfg" --checkpoint "$tmp/run/type/model.ckpt" --sampler euler 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "train score with an unknown sampler exits 2 (got $rc)"
grep -q "euler" <<<"$out" || fail "the unknown sampler is named: $out"
echo ok
