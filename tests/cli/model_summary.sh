#!/usr/bin/env bash
# model summary prints docs/design/cascade.md's exact block counts and rejects bad configs with exit 2.
set -u
bin="$1"; src="$2"
out="$("$bin" model summary --config "$src/configs/models/bedroom_paper.json" --depth 0)" || { echo "FAIL: run"; exit 1; }
grep -q "stage type: .*transformer blocks 28224000" <<<"$out" || { echo "FAIL: S1 blocks"; exit 1; }
grep -q "stage box: .*transformer blocks 34129920" <<<"$out" || { echo "FAIL: S4 blocks"; exit 1; }
"$bin" model summary 2>/dev/null; [[ $? -eq 2 ]] || { echo "FAIL: missing --config"; exit 1; }
"$bin" model summary --config /nonexistent.json 2>/dev/null; [[ $? -eq 2 ]] || { echo "FAIL: missing file"; exit 1; }
echo ok
