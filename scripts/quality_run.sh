#!/usr/bin/env bash
# Issue #21's scorecard for one model set: everything its "Done when" measures,
# in one run, with each figure set against its bar.
#   1. real reference: `eval --real TREE:train --gen TREE:test` (the test rooms' own TKL);
#   2. generation on every test floor plan, one sample each, UniPC-15, the networks
#      alone, then `eval --real TREE:train` (and again with --layout-guidance W if asked);
#   3. graph-conditioned generation from the test rooms' own graphs, networks alone and
#      refined (scripts/compliance_run.sh on all test rooms);
#   4. the relation VAE's test edge accuracy, mean of five slot seeds (`vae eval`);
#   5. TKL's noise at this sample size: TKL of 10 samples per test floor plan (METRICS.md's
#      1000-scene protocol) and of random real train subsets as large as the test split.
# OUT_DIR/summary.md has the table. Re-run it after every retraining.
set -u

usage() {
  cat <<'EOF'
Usage: scripts/quality_run.sh [options] MODELS_DIR DATA_DIR ROOM_TYPE OUT_DIR

  MODELS_DIR  a model set (type/, property/, cotrain/, relation_latent/), e.g. models/bedroom
  DATA_DIR    the ATISS tree of ROOM_TYPE (e.g. ../shared/data/ssr3dfront/bedroom); its test split is scored
  ROOM_TYPE   bedroom, livingroom or diningroom
  OUT_DIR     samples, logs, JSON, OUT_DIR/summary.md

Options:
  --bin PATH        caslayout binary (default: $CASLAYOUT_BIN or build/caslayout)
  --guidance W      also generate with --layout-guidance W (reported beside the networks alone)
  --box-sampler S   also generate with `sample --box-sampler S` (e.g. ddpm:15; reported beside)
  --skip PARTS      comma list of parts to skip: gen, graph, vae, tkl (reuses their earlier outputs)
  --tkl-draws K     real train subsets drawn for TKL's noise (default 12)
  --threads T       threads for sampling and eval (default 1)
  --help            this text

Bars (issue #21): R_out exact <= 35 / 20 / 16 % (bedroom / living / dining); IoU AABB <= 0.7 %;
TKL <= 2 x the real test rooms' TKL against train; SCA* <= 65 %; objects per room within 10 % of
the real train rooms'; R_walk >= real - 3 points; graph compliance >= 75 % networks alone and
>= 93 % refined, refined rooms under the same R_out and IoU bars; VAE test edge accuracy >= 97 %.
Exit 0 when every run succeeded (whether or not the bars hold), 1 when a run failed, 2 on bad usage.
EOF
}

src="$(cd "$(dirname "$0")/.." && pwd)"
bin="${CASLAYOUT_BIN:-$src/build/caslayout}"
guidance=""
box_sampler=""
skip=""
threads=1
tkl_draws=12
pos=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --help|-h) usage; exit 0 ;;
    --bin) bin="$2"; shift 2 ;;
    --guidance) guidance="$2"; shift 2 ;;
    --box-sampler) box_sampler="$2"; shift 2 ;;
    --skip) skip="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --tkl-draws) tkl_draws="$2"; shift 2 ;;
    -*) echo "quality_run.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) pos+=("$1"); shift ;;
  esac
done
if [[ ${#pos[@]} -ne 4 ]]; then
  echo "quality_run.sh: expected MODELS_DIR DATA_DIR ROOM_TYPE OUT_DIR, got ${#pos[@]} arguments (see --help)" >&2
  exit 2
fi
models="$(realpath "${pos[0]}")"; data="$(realpath "${pos[1]}")"; room_type="${pos[2]}"; out="${pos[3]}"
[[ -x "$bin" ]] || { echo "quality_run.sh: no caslayout binary at $bin (--bin PATH)" >&2; exit 2; }
bin="$(realpath "$bin")"
[[ -d "$models" ]] || { echo "quality_run.sh: MODELS_DIR $models is not a folder" >&2; exit 2; }
[[ -d "$data" ]] || { echo "quality_run.sh: DATA_DIR $data is not a folder" >&2; exit 2; }
case "$room_type" in bedroom|livingroom|diningroom) ;; *)
  echo "quality_run.sh: ROOM_TYPE must be bedroom, livingroom or diningroom, got \"$room_type\"" >&2; exit 2 ;;
esac
[[ -z "$guidance" || "$guidance" =~ ^[0-9]*\.?[0-9]+$ ]] ||
  { echo "quality_run.sh: --guidance expects a non-negative number, got \"$guidance\"" >&2; exit 2; }
[[ -z "$box_sampler" || "$box_sampler" =~ ^[a-z0-9+-]+(:[0-9]+)?$ ]] ||
  { echo "quality_run.sh: --box-sampler expects PRESET[:STEPS], got \"$box_sampler\"" >&2; exit 2; }
[[ "$tkl_draws" =~ ^[0-9]+$ ]] ||
  { echo "quality_run.sh: --tkl-draws expects a whole number, got \"$tkl_draws\"" >&2; exit 2; }
mkdir -p "$out"; out="$(realpath "$out")"
cd "$src" || exit 2  # relation configs are found relative to the repository
export OMP_NUM_THREADS="$threads"
skipped() { [[ ",$skip," == *",$1,"* ]]; }
status=0
log() { echo "quality_run.sh: $*" >&2; }

eval_set() {  # gen-path json
  "$bin" eval --real "$data:train" --gen "$1" --room-type "$room_type" --json "$2" --quiet > "${2%.json}.txt" 2>&1 ||
    { log "eval of $1 failed, see ${2%.json}.txt"; status=1; }
}

generate() {  # name extra-flags...
  local name="$1"; shift
  rm -rf "$out/$name"; mkdir -p "$out/$name"
  log "sampling $name on the test split"
  "$bin" sample generate --models "$models" --room "$data" --split test --n 1 --sampler unipc --steps 15 \
      --seed 0 --threads "$threads" --mesh none --no-png --out "$out/$name/samples" "$@" \
      2> "$out/$name/sample.log" || { log "sampling $name failed, see $out/$name/sample.log"; status=1; return 1; }
  eval_set "$out/$name/samples" "$out/$name/eval.json"
}

if ! skipped gen; then
  log "real test rooms against train"
  eval_set "$data:test" "$out/real_test.json"
  generate model
  [[ -n "$guidance" ]] && generate "guided" --layout-guidance "$guidance"
  [[ -n "$box_sampler" ]] && generate "box_sampler" --box-sampler "$box_sampler"
fi

n_test=$(awk -F, '$2=="test"' "$data"/*splits*.csv 2>/dev/null | wc -l)

if ! skipped graph; then
  log "graph-conditioned generation on the test rooms"
  "$src/scripts/compliance_run.sh" --bin "$bin" --rooms "$( ((n_test > 0)) && echo "$n_test" || echo 100000)" "$models" "$data" "$room_type" "$out/graph" \
      > "$out/graph.txt" 2>&1 || { log "compliance run failed, see $out/graph.txt"; status=1; }
fi

# TKL on one sample per floor plan is dominated by which rare classes happen to be drawn: a class of
# train frequency p that no sample shows costs p·ln(p/1e-6). So beside the bar's figure, measure the
# same model on 10 samples per floor plan, and real train rooms in subsets of the test split's size.
real_subset() {  # seed folder: symlinks to n_test random train rooms of the tree
  local seed="$1" dir="$2" id room
  rm -rf "$dir"; mkdir -p "$dir"
  # awk's seeded rand() gives each seed its own draw (shuf with a repeated --random-source does not)
  awk -F, -v seed="$seed" 'BEGIN {srand(seed)} $2=="train" {printf "%.12f\t%s\n", rand(), $1}' "$data"/*splits*.csv |
    sort -n | cut -f2 | head -n "$n_test" |
    while read -r id; do
      for room in "$data"/*_"$id"; do [[ -d "$room" ]] && ln -s "$room" "$dir/$(basename "$room")"; done
    done
}
if ! skipped tkl; then
  log "TKL at 10 samples per test floor plan"
  rm -rf "$out/tkl"; mkdir -p "$out/tkl"
  # TKL reads the classes only: S1 and S2 (S2 gives the boxes the sizes eval checks) are enough.
  if "$bin" sample generate --models "$models" --room "$data" --split test --n 10 --sampler unipc --steps 15 \
      --seed 0 --threads "$threads" --last-stage property --mesh none --no-png --out "$out/tkl/samples" \
      2> "$out/tkl/sample.log"; then
    "$bin" eval --real "$data:train" --gen "$out/tkl/samples" --room-type "$room_type" --metrics tkl \
        --json "$out/tkl/eval_n10.json" --quiet > "$out/tkl/eval_n10.txt" 2>&1 ||
      { log "TKL eval of 10 samples per plan failed, see $out/tkl/eval_n10.txt"; status=1; }
  else
    log "sampling 10 per plan failed, see $out/tkl/sample.log"; status=1
  fi
  if [[ "$n_test" -gt 0 ]]; then
    log "TKL of $tkl_draws real train subsets of $n_test rooms"
    for ((k = 1; k <= tkl_draws; k++)); do
      real_subset "$k" "$out/tkl/real_subset"
      "$bin" eval --real "$data:train" --gen "$out/tkl/real_subset" --room-type "$room_type" --metrics tkl \
          --json "$out/tkl/real_subset_$k.json" --quiet > /dev/null 2>&1 ||
        { log "TKL eval of real subset $k failed"; status=1; }
    done
    rm -rf "$out/tkl/real_subset"
  fi
fi

if ! skipped vae; then
  for s in 1 2 3 4 5; do
    "$bin" vae eval "$data" --checkpoint "$models/cotrain/model.ckpt" --split test --seed "$s" \
        --threads "$threads" --json "$out/vae_seed$s.json" > "$out/vae_seed$s.txt" 2>&1 ||
      { log "vae eval seed $s failed, see $out/vae_seed$s.txt"; status=1; }
  done
fi

python3 - "$out" "$room_type" "$models" "$box_sampler" <<'EOF' | tee "$out/summary.md"
import glob, json, os, sys
out, room, models, box_sampler = sys.argv[1:5]
rout_bar = {"bedroom": 35.0, "livingroom": 20.0, "diningroom": 16.0}[room]
def load(p):
    return json.load(open(p)) if os.path.exists(p) else None
def val(d, k):
    m = (d or {}).get("metrics", {}).get(k, {})
    return m.get("value"), m.get("reference")
def mark(ok):
    return "—" if ok is None else ("yes" if ok else "**no**")
real = load(os.path.join(out, "real_test.json"))
tkl_real = val(real, "tkl")[0]
print(f"# {room}: issue #21 scorecard for {models}\n")
print("Test split, one sample per floor plan, UniPC-15, seed 0; `eval --real <tree>:train`.\n")
bs_label = f"box stage {box_sampler or '—'}"
print(f"| figure | networks alone | guided | {bs_label} | real | bar | holds |")
print("|---|---|---|---|---|---|---|")
gen, gd = load(os.path.join(out, "model", "eval.json")), load(os.path.join(out, "guided", "eval.json"))
bs = load(os.path.join(out, "box_sampler", "eval.json")) if box_sampler else None
def row(label, key, scale, bar_text, test):
    g, ref = val(gen, key)
    q, _ = val(gd, key)
    b, _ = val(bs, key)
    f = lambda v: "—" if v is None else f"{v * scale:.2f}"
    print(f"| {label} | {f(g)} | {f(q)} | {f(b)} | {f(ref)} | {bar_text} | {mark(None if g is None else test(g * scale, ref))} |")
row("R_out exact %", "r_out_exact", 100, f"≤ {rout_bar:g}", lambda v, r: v <= rout_bar)
row("IoU AABB %", "iou_aabb", 100, "≤ 0.7", lambda v, r: v <= 0.7)
tkl_bar = None if tkl_real is None else 2 * tkl_real * 100
row("TKL ×10²", "tkl", 100, "—" if tkl_bar is None else f"≤ {tkl_bar:.2f} (2 × real test {tkl_real * 100:.2f})",
    lambda v, r: tkl_bar is not None and v <= tkl_bar)
row("count KL ×10² (context)", "count_kl", 100, "no bar; objects per room of each class (docs/design/metrics.md §3b)",
    lambda v, r: None)
row("SCA* %", "sca", 100, "≤ 65", lambda v, r: v <= 65)
row("R_walk (paper) %", "r_walk", 100, "≥ real − 3", lambda v, r: r is not None and v >= 100 * r - 3)
row("wall contact % (context)", "wall_contact", 100, "no bar; real furniture stands against walls", lambda v, r: None)
row("into a wall % (context)", "wall_cross", 100, "no bar", lambda v, r: None)
def per_room(d, side):
    s = (d or {}).get(side) or {}
    return s["objects"] / s["rooms"] if s.get("rooms") else None
g, q, b, r = per_room(gen, "generated"), per_room(gd, "generated"), per_room(bs, "generated"), per_room(gen, "real")
f = lambda v: "—" if v is None else f"{v:.2f}"
ok = None if g is None or r is None else abs(g - r) <= 0.1 * r
print(f"| objects per room | {f(g)} | {f(q)} | {f(b)} | {f(r)} (test {f(per_room(real, 'generated'))}) | ±10 % | {mark(ok)} |")
print()
n10 = val(load(os.path.join(out, "tkl", "eval_n10.json")), "tkl")[0]
subs = sorted(v for v in (val(load(p), "tkl")[0] for p in glob.glob(os.path.join(out, "tkl", "real_subset_*.json")))
              if v is not None)
if n10 is not None or subs:
    print("TKL's noise (context, no bar): one sample per floor plan draws few objects of the rarest classes.\n")
    if n10 is not None:
        print(f"- the model, 10 samples per test floor plan (METRICS.md's 1000 scenes): TKL ×10² {100 * n10:.2f}")
    if subs:
        med = subs[len(subs) // 2] if len(subs) % 2 else (subs[len(subs) // 2 - 1] + subs[len(subs) // 2]) / 2
        share = sum(1 for v in subs if tkl_bar is not None and 100 * v <= tkl_bar)
        print(f"- {len(subs)} random subsets of the real train rooms, as many as the test split: TKL ×10² "
              f"{100 * subs[0]:.2f} / {100 * med:.2f} / {100 * subs[-1]:.2f} (min / median / max); "
              f"{share} of {len(subs)} under the bar")
    print()
gr = os.path.join(out, "graph")
if os.path.isdir(gr):
    print("Graph-conditioned generation from the test rooms' own graphs (`scripts/compliance_run.sh`):\n")
    print("| config | compliance % | R_out exact % | IoU AABB % | bar | holds |")
    print("|---|---|---|---|---|---|")
    for cfg, bar in [("model", 75.0), ("refine", 93.0)]:
        c = load(os.path.join(gr, cfg, "compliance.json"))
        if not c:
            continue
        o = c.get("overall", {})
        comp = 100.0 * o["satisfied"] / o["total"] if o.get("total") else None
        full = load(os.path.join(gr, cfg, "eval.json"))  # compliance_run.sh's iou,out eval: AABB and OBB
        ro, io = val(full, "r_out_exact")[0], val(full, "iou_aabb")[0]
        holds = comp is not None and comp >= bar
        if cfg == "refine":
            holds = holds and ro is not None and io is not None and 100 * ro <= rout_bar and 100 * io <= 0.7
            bar_text = f"≥ {bar:g} %, R_out ≤ {rout_bar:g}, IoU ≤ 0.7"
        else:
            bar_text = f"≥ {bar:g} %"
        f = lambda v: "—" if v is None else f"{100 * v:.2f}"
        print(f"| {cfg} | {'—' if comp is None else f'{comp:.1f}'} | {f(ro)} | {f(io)} | {bar_text} | {mark(holds)} |")
    print()
accs = []
for p in sorted(glob.glob(os.path.join(out, "vae_seed*.json"))):
    d = load(p)
    a = d.get("edge_accuracy")
    if a is not None:
        accs.append(a)
if accs:
    m = 100 * sum(accs) / len(accs)
    print(f"Relation VAE test edge accuracy: {', '.join(f'{100 * a:.2f}' for a in accs)} → mean {m:.2f} % "
          f"(bar ≥ 97): {mark(m >= 97)}")
EOF
exit $status
