#!/usr/bin/env bash
# `mpirun -np N caslayout train` (docs/distributed.md) on the tiny fixture networks
# with dropout off: 2 and 3 ranks (3 splits the batch of 4 unevenly: 2 + 1 + 1)
# follow the one-process loss trajectory within float rounding; a run checkpointed
# on 2 ranks resumes on 3 and still matches; rank 0 alone writes the log; the
# recipe's later stages read what rank 0 wrote; time limits, SIGUSR1 and bad
# splits end every rank. Registered by tests/CMakeLists.txt only when CMake found MPI.
# Args: <caslayout> <srcdir> <mpirun>
set -u
bin="$1"
src="$2"
mpirun="${3:-mpirun}"
fail() { echo "FAIL: $*"; exit 1; }
command -v "$mpirun" >/dev/null || fail "no MPI launcher $mpirun"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# Root in containers: Open MPI refuses without these; 2 cores: more ranks than cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mpi() { "$mpirun" --oversubscribe -np "$@"; }

# Dropout off: the one thing whose draws a shard does not reproduce (docs/distributed.md).
sed -e 's/"dropout": 0.1/"dropout": 0.0/' "$src/tests/fixtures/train/tiny_model.json" >"$tmp/model.json"
# All val batches (7 rooms: 2 batches of at most 4), dealt out: one per rank on 2 ranks, 1 + 1 + 0 on 3.
sed -e "s#\"tiny_model.json\"#\"$tmp/model.json\"#" -e "s#\"../../../#\"$src/#g" \
    -e 's/"val_batches": 1/"val_batches": 3/' "$src/tests/fixtures/train/tiny_train.json" >"$tmp/cfg.json"
cfg="$tmp/cfg.json"

"$bin" train --config "$cfg" --stage type --out "$tmp/one" --threads 1 2>"$tmp/err1" || { cat "$tmp/err1"; fail "one process"; }
mpi 2 "$bin" train --config "$cfg" --stage type --out "$tmp/two" --threads 1 2>"$tmp/err2" ||
  { cat "$tmp/err2"; fail "2 ranks exit 0"; }
grep -q "data parallel: MPI" "$tmp/err2" || fail "2 ranks: says it runs data parallel"
grep -q "allreduce:" "$tmp/err2" || fail "2 ranks: reports the allreduce volume and time"
[[ $(grep -c "summary" "$tmp/err2") -eq 1 ]] || fail "rank 0 alone prints the summary"
[[ $(grep -c '"split":"train"' "$tmp/two/type/log.jsonl") -eq 30 ]] || fail "rank 0 alone logs: one line per step"
for f in model.ckpt step_00000030.ckpt; do [[ -f "$tmp/two/type/$f" ]] || fail "2 ranks write type/$f"; done
mpi 3 "$bin" train --config "$cfg" --stage type --out "$tmp/three" --threads 1 2>"$tmp/err3" ||
  { cat "$tmp/err3"; fail "3 ranks exit 0"; }

# Same losses, loss terms and gradient norms step by step (float tolerance).
compare() {  # log_a log_b first_step label
  python3 - "$1" "$2" "$3" "$4" <<'EOF' || exit 1
import json, sys
a, b, first, label = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
def load(p):
    return {r["step"]: r for r in map(json.loads, open(p)) if r["split"] == "train" and r["step"] >= first}
A, B = load(a), load(b)
if sorted(A) != sorted(B) or not A:
    sys.exit(f"FAIL: {label}: steps {sorted(B)} vs {sorted(A)}")
worst = 0.0
for s in A:
    for k in ("loss", "loss_eps", "loss_recon", "grad_norm", "valid_slots"):
        x, y = A[s][k], B[s][k]
        rel = abs(x - y) / max(1e-6, abs(x))
        worst = max(worst, rel)
        if rel > 1e-4:
            sys.exit(f"FAIL: {label}: step {s} {k} {y} vs {x} (one process)")
print(f"{label}: {len(A)} steps, worst relative difference {worst:.2e}")
EOF
}
compare "$tmp/one/type/log.jsonl" "$tmp/two/type/log.jsonl" 1 "2 ranks vs 1 process"
compare "$tmp/one/type/log.jsonl" "$tmp/three/type/log.jsonl" 1 "3 ranks (2+1+1 rooms) vs 1 process"
# Validation dealt out over the ranks: the same numbers as one process (2 and 3 ranks).
grep -q "2 batches" "$tmp/err2" || fail "validates on both val batches"
v1=$(grep '"split":"val"' "$tmp/one/type/log.jsonl" | tail -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["loss"])')
v2=$(grep '"split":"val"' "$tmp/two/type/log.jsonl" | tail -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["loss"])')
v3=$(grep '"split":"val"' "$tmp/three/type/log.jsonl" | tail -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["loss"])')
python3 -c "import sys; a,b=$v1,$v2; sys.exit(abs(a-b) > 1e-4*abs(a))" || fail "val loss $v2 on 2 ranks vs $v1"
python3 -c "import sys; a,b=$v1,$v3; sys.exit(abs(a-b) > 1e-4*abs(a))" || fail "val loss $v3 on 3 ranks vs $v1"

# Resume with a different number of ranks: the step-20 checkpoint of the 2-rank run on 3 ranks.
mkdir -p "$tmp/re"
cp -r "$tmp/two/type" "$tmp/re/type"
rm -f "$tmp/re/type/step_00000030.ckpt" "$tmp/re/type/model.ckpt"
[[ -f "$tmp/re/type/step_00000020.ckpt" ]] || fail "2 ranks keep the step-20 checkpoint"
mpi 3 "$bin" train --config "$cfg" --stage type --out "$tmp/re" --resume --threads 1 2>"$tmp/err4" ||
  { cat "$tmp/err4"; fail "resume on 3 ranks"; }
grep -q "resumed from" "$tmp/err4" || fail "says where it resumed from"
[[ $(grep -c '"split":"train"' "$tmp/re/type/log.jsonl") -eq 30 ]] || fail "the resumed log has 30 steps, no duplicates"
compare "$tmp/one/type/log.jsonl" "$tmp/re/type/log.jsonl" 21 "2 ranks to step 20, resumed on 3, vs 1 process"

# The recipe on 2 ranks: relation_latent reads OUT/cotrain/model.ckpt that rank 0 wrote.
mpi 2 "$bin" train --config "$cfg" --stage all --out "$tmp/all" --threads 1 2>"$tmp/err5" ||
  { cat "$tmp/err5"; fail "the recipe on 2 ranks"; }
for t in type property cotrain relation_latent; do [[ -f "$tmp/all/$t/model.ckpt" ]] || fail "recipe writes $t/model.ckpt"; done

# A time limit stops every rank at the same step, with a checkpoint.
sed -e 's#"type": {"steps": 30}#"type": {"steps": 1000000}#' "$cfg" >"$tmp/long.json"
timeout 120 "$mpirun" --oversubscribe -np 2 "$bin" train --config "$tmp/long.json" --stage type --out "$tmp/long" \
  --max-minutes 0.03 --threads 1 2>"$tmp/err6"; rc=$?
[[ $rc -eq 0 ]] || { cat "$tmp/err6"; fail "time limit on 2 ranks exits 0 (got $rc)"; }
grep -q "time limit" "$tmp/err6" || fail "says the time limit was reached"
ls "$tmp/long/type/"step_*.ckpt >/dev/null 2>&1 || fail "time limit writes a checkpoint"

# SIGUSR1 to mpirun (forwarded to every rank; Ctrl-C would kill the job): checkpoint, exit 130.
"$mpirun" --oversubscribe -np 2 "$bin" train --config "$tmp/long.json" --stage type --out "$tmp/sig" --threads 1 \
  2>"$tmp/err7" &
pid=$!
for _ in $(seq 1 600); do
  [[ -f "$tmp/sig/type/log.jsonl" ]] && [[ $(grep -c train "$tmp/sig/type/log.jsonl") -ge 3 ]] && break
  sleep 0.1
done
kill -USR1 "$pid"
wait "$pid"; rc=$?
[[ $rc -eq 130 ]] || { cat "$tmp/err7"; fail "SIGUSR1 under mpirun exits 130 (got $rc)"; }
ls "$tmp/sig/type/"step_*.ckpt >/dev/null 2>&1 || fail "SIGUSR1 writes a checkpoint"
grep -q "interrupted" "$tmp/err7" || fail "says it was interrupted"

# More ranks than rooms per batch: exit 2 on every rank, the reason named, no hang.
out="$(timeout 120 "$mpirun" --oversubscribe -np 5 "$bin" train --config "$cfg" --stage type --out "$tmp/five" \
  --threads 1 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || { echo "$out"; fail "batch 4 over 5 ranks exits 2 (got $rc)"; }
grep -q "cannot be split over 5 ranks" <<<"$out" || fail "names the split problem"
echo "ok"
