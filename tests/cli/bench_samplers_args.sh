#!/usr/bin/env bash
# bench samplers needs a mode: without one (or with a typo) it is a usage error, exit 2.
set -u
bin="$1"
"$bin" bench samplers 2>/dev/null; [[ $? -eq 2 ]] || { echo "FAIL: no mode"; exit 1; }
out="$("$bin" bench samplers --gausian 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || { echo "FAIL: typo exit $rc"; exit 1; }
grep -q -- "--gaussian" <<<"$out" || { echo "FAIL: no did-you-mean"; exit 1; }
# Trained-model mode: a missing --real, an unknown sampler preset and a missing model
# set are each exit 2 with the flag or the file named.
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
out="$("$bin" bench samplers --models "$tmp" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] && grep -q -- "--real" <<<"$out" || { echo "FAIL: --models without --real: $rc $out"; exit 1; }
out="$("$bin" bench samplers --models "$tmp" --real "$tmp" --samplers nosuch:10 2>&1)"; rc=$?
[[ $rc -eq 2 ]] && grep -q -- "--samplers" <<<"$out" || { echo "FAIL: bad sampler: $rc $out"; exit 1; }
out="$("$bin" bench samplers --models "$tmp" --real "$tmp" --samplers ddim:0 2>&1)"; rc=$?
[[ $rc -eq 2 ]] && grep -q -- "STEPS" <<<"$out" || { echo "FAIL: bad step count: $rc $out"; exit 1; }
out="$("$bin" bench samplers --models "$tmp/none" --real "$tmp" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] && grep -q "$tmp/none" <<<"$out" || { echo "FAIL: missing model set: $rc $out"; exit 1; }
echo ok
