#!/usr/bin/env bash
# The binary's contract: --help everywhere, exit 2 on usage errors with a
# message naming the problem, unknown commands rejected.
set -u
bin="$1"
fail() { echo "FAIL: $*"; exit 1; }
"$bin" --help | grep -q "commands:" || fail "--help lists commands"
"$bin" version | grep -q "caslayout" || fail "version prints"
"$bin" nosuchcommand 2>/dev/null; [[ $? -eq 2 ]] || fail "unknown command exits 2"
out="$("$bin" version --frobnicate 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "unknown flag exits 2 (got $rc)"
grep -q -- "--frobnicate" <<<"$out" || fail "unknown flag is named"
# Every registered command answers --help with exit 0 and a usage line.
while read -r cmd; do
  [[ -z "$cmd" ]] && continue
  # shellcheck disable=SC2086
  "$bin" $cmd --help | grep -q "usage: caslayout $cmd" || fail "'$cmd --help'"
done < <("$bin" --help | sed -n '/^commands:/,$p' | tail -n +2 | sed -E 's/^  ([a-z ]+[a-z])  +.*/\1/' | sed -E 's/ {2,}.*//')
echo "ok"
