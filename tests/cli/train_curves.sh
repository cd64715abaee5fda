#!/usr/bin/env bash
# `caslayout train curves` on a run folder made by hand: two stages with
# hand-written log.jsonl (train, val, sample and sample_reference lines). PNGs
# per stage, the CSV, a single stage folder, and the bad inputs (exit 2).
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# Two stages; box has a val split, sampled metrics and their reference values.
mkdir -p "$tmp/run/type" "$tmp/run/box" "$tmp/run/empty_dir"
{
  echo '{"split":"sample_reference","step":0,"r_out":0.25,"iou_aabb":0.01}'
  for s in $(seq 1 60); do
    printf '{"split":"train","step":%d,"loss":%s,"loss_eps":%s,"loss_recon":0.02,"grad_norm":1.1,"lr":0.0005,"time_s":%d}\n' \
      "$s" "$(awk -v s="$s" 'BEGIN{printf "%.4f", 1.0/(1+s/10)+0.05*((s*7)%5)/5}')" \
      "$(awk -v s="$s" 'BEGIN{printf "%.4f", 0.9/(1+s/10)}')" "$s"
    if (( s % 20 == 0 )); then
      printf '{"split":"val","step":%d,"loss":%s,"loss_eps":%s,"loss_recon":0.03}\n' \
        "$s" "$(awk -v s="$s" 'BEGIN{printf "%.4f", 1.1/(1+s/10)}')" "$(awk -v s="$s" 'BEGIN{printf "%.4f", 1.0/(1+s/10)}')"
    fi
    if (( s % 30 == 0 )); then
      printf '{"split":"sample","step":%d,"r_out":%s,"iou_aabb":0.02,"x0_err_t100":0.05}\n' "$s" \
        "$(awk -v s="$s" 'BEGIN{printf "%.2f", 0.6-s/300}')"
    fi
  done
  echo '{"split":"error","step":61,"message":"ignored"}'
} >"$tmp/run/box/log.jsonl"
{
  echo '{"split":"train","step":1,"loss":2.5,"loss_eps":2.5,"grad_norm":3,"lr":0.001,"time_s":0.5}'
  echo '{"split":"train","step":2,"loss":2.0,"loss_eps":2.0,"grad_norm":3,"lr":0.001,"time_s":1.0}'
  echo '{"split":"val","step":2,"loss":2.25,"loss_eps":2.25}'
  printf '{"split":"train","step":3,"lo'  # cut: the trainer is still writing
} >"$tmp/run/type/log.jsonl"

# The run root: one PNG per stage, next to its log, and the CSV.
"$bin" train curves "$tmp/run" --csv "$tmp/out/curves.csv" >"$tmp/out1" 2>"$tmp/err1"; rc=$?
[[ $rc -eq 0 ]] || { cat "$tmp/err1"; fail "run root exits 0 (got $rc)"; }
for st in type box; do
  f="$tmp/run/$st/curves.png"
  [[ -f "$f" ]] || fail "writes $st/curves.png"
  size=$(stat -c %s "$f")
  (( size > 3000 && size < 3000000 )) || fail "$st/curves.png has a plausible size ($size bytes)"
  [[ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" == "89504e470d0a1a0a" ]] || fail "$st/curves.png is a PNG"
  grep -q "$st/curves.png" "$tmp/out1" || fail "says it wrote $st/curves.png"
done
# Stages in training order; panel counts: box = loss + 2 terms + 3 sampled metrics, type = loss + 1 term.
[[ "$(grep -o '^[a-z_]*:' "$tmp/out1" | tr -d '\n')" == "type:box:csv:" ]] || { cat "$tmp/out1"; fail "stage order"; }
grep -q "^box: .*6 panels" "$tmp/out1" || { cat "$tmp/out1"; fail "box has 6 panels"; }
grep -q "^type: .*2 panels" "$tmp/out1" || { cat "$tmp/out1"; fail "type has 2 panels"; }
grep -q "^type: .*last line incomplete" "$tmp/out1" || fail "reports the cut last line"
grep -q "60 train" "$tmp/out1" || fail "counts the train lines"
[[ ! -e "$tmp/out/curves.csv.tmp" ]] || fail "no temporary CSV left behind"

csv="$tmp/out/curves.csv"
[[ -f "$csv" ]] || fail "writes the CSV"
[[ "$(head -n 1 "$csv")" == "stage,split,step,metric,value" ]] || fail "CSV header"
for want in "type,train,1,loss,2.5" "type,val,2,loss_eps,2.25" "box,train,60,lr,0.0005" "box,val,20,loss_recon,0.03" \
    "box,sample,30,r_out,0.5" "box,sample,60,x0_err_t100,0.05" "box,sample_reference,0,r_out,0.25"; do
  grep -qxF "$want" "$csv" || fail "CSV has the line $want"
done
grep -q ",error," "$csv" && fail "CSV leaves out the error lines"
# 60 train lines x 6 values + 3 val x 3 + 2 sample x 3 + 2 reference (box); 2 train x 5 + 1 val x 2 (type).
rows=$(($(wc -l <"$csv") - 1))
[[ $rows -eq $((360 + 9 + 6 + 2 + 10 + 2)) ]] || fail "CSV has every value once ($rows rows)"
grep -q "csv: .*$rows rows" "$tmp/out1" || fail "says how many CSV rows it wrote"

# --out with several stages: FILE_<stage>.png.
"$bin" train curves "$tmp/run" --out "$tmp/pics/c.png" --smooth 5 >"$tmp/out2" 2>&1 || { cat "$tmp/out2"; fail "--out exits 0"; }
[[ -f "$tmp/pics/c_type.png" && -f "$tmp/pics/c_box.png" ]] || fail "--out X.png writes X_<stage>.png"
grep -q "mean of 5" "$tmp/out2" || fail "--smooth sets the running-mean window"

# A stage folder: one PNG at --out.
"$bin" train curves "$tmp/run/box" --out "$tmp/box.png" >"$tmp/out3" 2>&1 || { cat "$tmp/out3"; fail "stage folder exits 0"; }
[[ -f "$tmp/box.png" ]] || fail "stage folder writes --out"
[[ $(grep -c "png" "$tmp/out3") -eq 1 ]] || fail "one PNG for a stage folder"

# Bad input: no log.jsonl anywhere, a malformed line in the middle, a missing folder.
out="$("$bin" train curves "$tmp/run/empty_dir" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "folder without log.jsonl exits 2 (got $rc)"
grep -q "empty_dir" <<<"$out" || fail "the message names the folder"
grep -q "no log.jsonl" <<<"$out" || fail "the message says no log.jsonl was found"
mkdir -p "$tmp/bad/box"
{ echo '{"split":"train","step":1,"loss":1}'; echo '{"split":"train",'; echo '{"split":"train","step":3,"loss":1}'; } \
  >"$tmp/bad/box/log.jsonl"
out="$("$bin" train curves "$tmp/bad" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "malformed log line exits 2 (got $rc)"
grep -q "bad/box/log.jsonl:2" <<<"$out" || { echo "$out"; fail "the message names file and line"; }
out="$("$bin" train curves "$tmp/nope" 2>&1)"; [[ $? -eq 2 ]] || fail "missing folder exits 2"
grep -q "nope" <<<"$out" || fail "the missing folder is named"
"$bin" train curves 2>/dev/null; [[ $? -eq 2 ]] || fail "no RUN exits 2"
"$bin" train curves "$tmp/run" --smooth -1 2>/dev/null; [[ $? -eq 2 ]] || fail "--smooth -1 exits 2"

# --help
out="$("$bin" train curves --help)"; rc=$?
[[ $rc -eq 0 ]] || fail "--help exits 0"
grep -q -- "--csv" <<<"$out" || fail "--help lists --csv"
grep -q "RUN" <<<"$out" || fail "--help names RUN"
echo "ok"
