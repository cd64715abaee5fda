#!/usr/bin/env bash
# bench samplers needs a mode: without one (or with a typo) it is a usage error, exit 2.
set -u
bin="$1"
"$bin" bench samplers 2>/dev/null; [[ $? -eq 2 ]] || { echo "FAIL: no mode"; exit 1; }
out="$("$bin" bench samplers --gausian 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || { echo "FAIL: typo exit $rc"; exit 1; }
grep -q -- "--gaussian" <<<"$out" || { echo "FAIL: no did-you-mean"; exit 1; }
echo ok
