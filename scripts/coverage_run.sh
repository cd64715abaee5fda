#!/usr/bin/env bash
# Issue #8 coverage run: every task (generate, rearrange, complete, graph, edit) on the
# first N test rooms of each room type with every sampler, then `caslayout sample
# check` on what each run wrote (kept attributes bit for bit, <= n_max objects, no
# NaN, known classes). Prints and writes a Markdown table of timings and check
# results. Exit 0 when every run succeeded and every check held, 1 otherwise.
set -u

usage() {
  cat <<'EOF'
Usage: scripts/coverage_run.sh [options]

Runs caslayout sample generate|rearrange|complete|graph|edit on the first --rooms
rooms of the test split of DATA/<room type> with the bundled models/<room type>,
for every sampler, and checks every written sample with `caslayout sample check`.

Options:
  --bin PATH          caslayout binary (default: build/caslayout; copy it to /tmp for long runs)
  --data DIR          ATISS trees DIR/<room type> (default: /work/shared/data/ssr3dfront)
  --models DIR        model sets DIR/<room type> (default: models)
  --room-types LIST   comma list (default: bedroom,livingroom,diningroom)
  --samplers LIST     comma list of preset:steps
                      (default: ddpm:1000,ddim:50,dpm++2m:25,dpm++3m:25,unipc:15)
  --tasks LIST        comma list (default: generate,rearrange,complete,graph,edit)
  --rooms N           first N rooms of the test split (default: 20)
  --batch B           scenes per network batch (default: 20)
  --threads T         worker threads (default: 1)
  --out DIR           samples, logs and the table (default: out/coverage)
  --timeout-min M     per sample run (default: 60)
  --help              this text

Task flags: complete --keep-objects 2; graph --graph-from-room --no-complete (each
room's own sparse graph, its objects' classes kept); edit --keep all=type,size.
The table goes to stdout and to OUT/coverage.md; each run's stderr to OUT/logs/.
EOF
}

src="$(cd "$(dirname "$0")/.." && pwd)"
bin="$src/build/caslayout"
data="/work/shared/data/ssr3dfront"
models="$src/models"
room_types="bedroom,livingroom,diningroom"
samplers="ddpm:1000,ddim:50,dpm++2m:25,dpm++3m:25,unipc:15"
tasks="generate,rearrange,complete,graph,edit"
rooms=20
batch=20
threads=1
out="out/coverage"
timeout_min=60

while [[ $# -gt 0 ]]; do
  case "$1" in
    --help|-h) usage; exit 0 ;;
    --bin) bin="$2"; shift 2 ;;
    --data) data="$2"; shift 2 ;;
    --models) models="$2"; shift 2 ;;
    --room-types) room_types="$2"; shift 2 ;;
    --samplers) samplers="$2"; shift 2 ;;
    --tasks) tasks="$2"; shift 2 ;;
    --rooms) rooms="$2"; shift 2 ;;
    --batch) batch="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --timeout-min) timeout_min="$2"; shift 2 ;;
    *) echo "coverage_run.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -x "$bin" ]] || { echo "coverage_run.sh: no caslayout binary at $bin (--bin)" >&2; exit 2; }
for rt in ${room_types//,/ }; do
  [[ -d "$data/$rt" ]] || { echo "coverage_run.sh: no data tree $data/$rt (--data)" >&2; exit 2; }
  [[ -d "$models/$rt" ]] || { echo "coverage_run.sh: no model set $models/$rt (--models)" >&2; exit 2; }
done

mkdir -p "$out/logs"
table="$out/coverage.md"
bad=0
{
  echo "| room type | sampler | task | scenes | objects / scene | s in all | ms / scene | check |"
  echo "|---|---|---|---|---|---|---|---|"
} >"$table.tmp"
cat "$table.tmp"

task_flags() {
  case "$1" in
    complete) echo "--keep-objects 2" ;;
    graph) echo "--graph-from-room --no-complete" ;;
    edit) echo "--keep all=type,size" ;;
    *) echo "" ;;
  esac
}

for rt in ${room_types//,/ }; do
  for sm in ${samplers//,/ }; do
    preset="${sm%%:*}"
    steps="${sm#*:}"
    [[ "$steps" == "$sm" ]] && steps=0
    label="$preset-$steps"
    for task in ${tasks//,/ }; do
      name="${rt}_${label}_${task}"
      dir="$out/samples/$name"
      log="$out/logs/$name.log"
      rm -rf "$dir"
      # shellcheck disable=SC2046
      common=(--models "$models/$rt" --room "$data/$rt" --split test --limit "$rooms" $(task_flags "$task"))
      timeout "$((timeout_min * 60))" "$bin" sample "$task" "${common[@]}" --sampler "$preset" --steps "$steps" \
        --batch "$batch" --threads "$threads" --seed 1 --out "$dir" --no-png --no-contact-sheet --mesh none \
        >"$log" 2>&1
      rc=$?
      if [[ $rc -ne 0 ]]; then
        bad=1
        row="| $rt | $label | $task | - | - | - | - | **run failed (exit $rc)**, see $log |"
      else
        # "sample <task>: 20 scenes in 12.34 s (617.00 ms per scene); ..."
        summary="$(grep -E "^sample $task: [0-9]+ scenes in" "$log" | tail -1)"
        scenes="$(sed -E 's/^sample [a-z]+: ([0-9]+) scenes in.*/\1/' <<<"$summary")"
        secs="$(sed -E 's/.* scenes in ([0-9.]+) s .*/\1/' <<<"$summary")"
        ms="$(sed -E 's/.*\(([0-9.]+) ms per scene\).*/\1/' <<<"$summary")"
        objs="$(grep -E "^sample: [0-9.]+ objects per scene" "$log" | sed -E 's/^sample: ([0-9.]+) .*/\1/')"
        "$bin" sample check --task "$task" "${common[@]}" --samples "$dir" --json "$dir/check.json" \
          >"$log.check" 2>&1
        crc=$?
        line="$(grep -E "^sample check" "$log.check" | tail -1)"
        if [[ $crc -eq 0 ]]; then
          check="ok (${line#*: })"
        else
          bad=1
          check="**FAILED (exit $crc)**: ${line#*: } see $log.check"
        fi
        row="| $rt | $label | $task | $scenes | $objs | $secs | $ms | $check |"
      fi
      echo "$row" | tee -a "$table.tmp"
    done
  done
done
mv "$table.tmp" "$table"
echo "table: $table"
[[ $bad -eq 0 ]] || { echo "coverage_run.sh: some runs or checks FAILED" >&2; exit 1; }
echo "coverage_run.sh: every run succeeded and every check held"
