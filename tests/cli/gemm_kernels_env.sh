#!/usr/bin/env bash
# The GEMM kernel level: `version` names it, CASLAYOUT_KERNELS picks any level the
# CPU runs, and an unknown level or one the CPU lacks exits 2 with a message; and the
# batch-1 helper thread (core/pair_thread.h) is on unless CASLAYOUT_PAIR=0.
set -u
bin="$1"
fail() { echo "FAIL: $*"; exit 1; }
info="$("$bin" version)" || fail "version runs"
grep -q "gemm kernels: " <<<"$info" || fail "version names the kernels"
levels="$(sed -n 's/.*this CPU runs: \([^;]*\);.*/\1/p' <<<"$info")"
[[ -n "$levels" ]] || fail "version lists the levels the CPU runs"
CASLAYOUT_KERNELS=generic "$bin" version | grep -q "gemm kernels: generic" || fail "CASLAYOUT_KERNELS=generic"
out="$(CASLAYOUT_KERNELS=sse9 "$bin" version 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "an unknown level exits 2 (got $rc)"
grep -q "CASLAYOUT_KERNELS=sse9" <<<"$out" || fail "an unknown level is named"
for l in avx512 avx2; do
  if grep -qw "$l" <<<"$levels"; then
    CASLAYOUT_KERNELS=$l "$bin" version | grep -q "gemm kernels: $l" || fail "CASLAYOUT_KERNELS=$l"
  else
    out="$(CASLAYOUT_KERNELS=$l "$bin" version 2>&1)"; rc=$?
    [[ $rc -eq 2 ]] || fail "a level the CPU lacks ($l) exits 2 (got $rc)"
    grep -q "cannot run the $l kernels" <<<"$out" || fail "the refusal of $l says why"
  fi
done
# The batch-1 helper thread: on by default, CASLAYOUT_PAIR=0 turns it off.
grep -q "batch-1 helper thread.*: on" <<<"$info" || fail "version says the batch-1 helper thread is on"
CASLAYOUT_PAIR=0 "$bin" version | grep -q "batch-1 helper thread.*: off" || fail "CASLAYOUT_PAIR=0 turns it off"
echo ok
