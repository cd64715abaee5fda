#!/usr/bin/env bash
# Graph-conditioned compliance (issue #8) with and without relation refinement:
# `caslayout sample graph --graph-from-room --no-complete` on the first N test rooms
# of one room type, UniPC-15, 1 thread, in three configurations, then
# `caslayout eval` (IoU, R_out) on each.
# Re-run it after replacing the models; docs/inference.md has the figures it gave.
set -u

usage() {
  cat <<'EOF'
Usage: scripts/compliance_run.sh [options] MODELS_DIR DATA_DIR ROOM_TYPE OUT_DIR

  MODELS_DIR  a model set (the output folder of `caslayout train`, e.g. models/bedroom)
  DATA_DIR    an ATISS tree of ROOM_TYPE (e.g. /work/shared/data/ssr3dfront/bedroom); its test split is used
  ROOM_TYPE   bedroom, livingroom or diningroom
  OUT_DIR     samples, logs, JSON and OUT_DIR/summary.md

Configurations (all: --graph-from-room --no-complete --sampler unipc --steps 15 --seed 0 --threads 1):
  model   --refine-steps 0 --no-symmetry-ties   the networks alone
  ties    --refine-steps 0                      symmetric ties after the property stage only
  refine  (defaults)                            ties + relation refinement (--refine-steps 40)

Options:
  --bin PATH     caslayout binary (default: $CASLAYOUT_BIN or build/caslayout; copy it to /tmp for long runs)
  --rooms N      first N test rooms (default: 20)
  --batch B      scenes per network batch (default: 16)
  --timing       also run `refine` at --batch 1 and --batch 64 and report the refinement ms per scene
  --timeout-min M  per sample run (default: 30)
  --help         this text

Exit 0 when every run succeeded, 1 otherwise. The per-run stderr is OUT_DIR/<config>/sample.log.
EOF
}

src="$(cd "$(dirname "$0")/.." && pwd)"
bin="${CASLAYOUT_BIN:-$src/build/caslayout}"
rooms=20
batch=16
timing=0
timeout_min=30
pos=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --help|-h) usage; exit 0 ;;
    --bin) bin="$2"; shift 2 ;;
    --rooms) rooms="$2"; shift 2 ;;
    --batch) batch="$2"; shift 2 ;;
    --timing) timing=1; shift ;;
    --timeout-min) timeout_min="$2"; shift 2 ;;
    -*) echo "compliance_run.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) pos+=("$1"); shift ;;
  esac
done
if [[ ${#pos[@]} -ne 4 ]]; then
  echo "compliance_run.sh: expected MODELS_DIR DATA_DIR ROOM_TYPE OUT_DIR, got ${#pos[@]} arguments (see --help)" >&2
  exit 2
fi
models="${pos[0]}"; data="${pos[1]}"; room_type="${pos[2]}"; out="${pos[3]}"
[[ -x "$bin" ]] || { echo "compliance_run.sh: no caslayout binary at $bin (--bin PATH)" >&2; exit 2; }
[[ -d "$models" ]] || { echo "compliance_run.sh: MODELS_DIR $models is not a folder" >&2; exit 2; }
[[ -d "$data" ]] || { echo "compliance_run.sh: DATA_DIR $data is not a folder" >&2; exit 2; }
case "$room_type" in bedroom|livingroom|diningroom) ;; *)
  echo "compliance_run.sh: ROOM_TYPE must be bedroom, livingroom or diningroom, got \"$room_type\"" >&2; exit 2 ;;
esac
mkdir -p "$out"
# The relation configs are found relative to the working directory.
cd "$src" || exit 2

export OMP_NUM_THREADS=1
common=(--models "$models" --room "$data" --split test --limit "$rooms" --graph-from-room --no-complete
        --sampler unipc --steps 15 --seed 0 --threads 1 --no-png --no-contact-sheet --mesh none)
status=0

run_sample() {  # name batch extra-flags...
  local name="$1" b="$2"; shift 2
  local dir="$out/$name"
  rm -rf "$dir"; mkdir -p "$dir"
  if ! timeout "$((timeout_min * 60))" "$bin" sample graph "${common[@]}" --batch "$b" --out "$dir/samples" \
      --compliance-json "$dir/compliance.json" "$@" 2> "$dir/sample.log"; then
    echo "compliance_run.sh: sample run $name failed, see $dir/sample.log" >&2
    status=1
    return 1
  fi
}

for cfg in model ties refine; do
  case "$cfg" in
    model) flags=(--refine-steps 0 --no-symmetry-ties) ;;
    ties) flags=(--refine-steps 0) ;;
    refine) flags=() ;;
  esac
  run_sample "$cfg" "$batch" "${flags[@]}" || continue
  # Compliance comes from the sample run (the graphs of the rooms as sampled, with
  # their walls reduced to the models' m_max); `eval --graphs real` extracts them from
  # the unreduced rooms, whose wall nodes a reduced layout does not have.
  if ! "$bin" eval --real "$data:test" --gen "$out/$cfg/samples" --metrics iou,out \
      --room-type "$room_type" --json "$out/$cfg/eval.json" --quiet > "$out/$cfg/eval.txt" 2>&1; then
    echo "compliance_run.sh: eval of $cfg failed, see $out/$cfg/eval.txt" >&2
    status=1
  fi
done
if [[ $timing -eq 1 ]]; then
  run_sample refine_b1 1
  run_sample refine_b64 64
else
  rm -rf "$out/refine_b1" "$out/refine_b64"  # no stale rows from an earlier --timing run
fi

python3 - "$out" "$room_type" "$rooms" <<'EOF' | tee "$out/summary.md"
import json, os, re, sys
out, room_type, rooms = sys.argv[1], sys.argv[2], sys.argv[3]
rows = ["direction", "distance", "alignment", "symmetry", "wall_distance", "door_window_distance"]
def pct(c):
    return "n/a" if not c or c.get("total", 0) == 0 else "%.1f" % (100.0 * c["satisfied"] / c["total"])
def refine_ms(log):
    m = re.search(r"refine\s+[\d.]+ ms total, ([\d.]+) ms per scene", log)
    return m.group(1) if m else "-"
def scene_ms(log):
    m = re.search(r"scenes in [\d.]+ s \(([\d.]+) ms per scene\)", log)
    return m.group(1) if m else "-"
print(f"{room_type}, first {rooms} test rooms, UniPC-15, 1 thread\n")
print("| config | " + " | ".join(rows) + " | overall | IoU exact [%] | R_out exact [%] | ms per scene | refine ms per scene |")
print("|---" * (len(rows) + 6) + "|")
for cfg in ["model", "ties", "refine", "refine_b1", "refine_b64"]:
    d = os.path.join(out, cfg)
    if not os.path.exists(os.path.join(d, "compliance.json")):
        continue
    c = json.load(open(os.path.join(d, "compliance.json")))
    log = open(os.path.join(d, "sample.log")).read()
    iou = rout = "-"
    ev = os.path.join(d, "eval.json")
    if os.path.exists(ev):
        m = json.load(open(ev))["metrics"]
        iou = "%.2f" % (100 * m["iou_obb"]["value"]) if m.get("iou_obb", {}).get("value") is not None else "-"
        rout = "%.2f" % (100 * m["r_out_exact"]["value"]) if m.get("r_out_exact", {}).get("value") is not None else "-"
    print(f"| {cfg} | " + " | ".join(pct(c.get(r)) for r in rows) + f" | {pct(c.get('overall'))} | {iou} | {rout} | "
          f"{scene_ms(log)} | {refine_ms(log)} |")
EOF
exit $status
