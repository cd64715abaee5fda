#!/usr/bin/env bash
# bench ops rejects bad flags with exit 2 (the benchmark itself is not run in the fast suite).
set -u
bin="$1"
"$bin" bench ops --threads 0 2>/dev/null; [[ $? -eq 2 ]] || { echo "FAIL: --threads 0"; exit 1; }
"$bin" bench ops --threads abc 2>/dev/null; [[ $? -eq 2 ]] || { echo "FAIL: --threads abc"; exit 1; }
echo ok
