#!/usr/bin/env bash
# `caslayout serve` as a process: flag errors exit 2 naming the flag, it listens on
# 127.0.0.1 (port 0 = a free one, written to --port-file), answers over HTTP, and
# SIGTERM stops it with exit 0.
set -u
bin="$1"
src="$2"
fail() { echo "FAIL: $*"; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
out="$("$bin" serve 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "serve without --models exits 2 (got $rc)"
grep -q -- "--models" <<<"$out" || fail "the message names --models: $out"
out="$("$bin" serve --models "$tmp/nothing" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "a missing model folder exits 2 (got $rc)"
grep -q "$tmp/nothing" <<<"$out" || fail "the message names the folder: $out"
out="$("$bin" serve --models "$src/models/bedroom" --rooms "$tmp/none.json" 2>&1)"; rc=$?
[[ $rc -eq 2 ]] || fail "a missing --rooms file exits 2 (got $rc)"

"$bin" serve --models "$src/models/bedroom" --rooms "$src/samples/ssr3dfront/bedroom" --split test --rooms-limit 2 \
  --port 0 --port-file "$tmp/port" --quiet >"$tmp/out" 2>"$tmp/err" &
pid=$!
for _ in $(seq 1 300); do [[ -s "$tmp/port" ]] && break; sleep 0.1; done
[[ -s "$tmp/port" ]] || { cat "$tmp/err"; kill "$pid"; fail "no port written"; }
port="$(cat "$tmp/port")"
grep -q "serving http://127.0.0.1:$port/" "$tmp/out" || fail "prints where it serves: $(cat "$tmp/out")"
# Listens on 127.0.0.1 only (by default).
grep -qiE ":$(printf '%04X' "$port") " /proc/net/tcp || fail "no socket on port $port"
awk -v p=":$(printf '%04X' "$port")" '$2 ~ p"$" && $4 == "0A" {print $2}' /proc/net/tcp | grep -qv '^0100007F' &&
  fail "listening on an address other than 127.0.0.1"
get() {
  exec 3<>"/dev/tcp/127.0.0.1/$port" || return 1
  printf 'GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n' "$1" >&3
  cat <&3
  exec 3<&-
}
resp="$(get /api/health)"
grep -q '"ok":true' <<<"$resp" || fail "health: $resp"
resp="$(get /api/rooms)"
grep -q '"rooms"' <<<"$resp" || fail "rooms: $resp"
resp="$(get '/../CMakeLists.txt')"
grep -q "HTTP/1.1 400" <<<"$resp" || fail "a path with .. gets 400: $resp"
grep -q "cmake_minimum_required" <<<"$resp" && fail "a file outside the served folders was served"
kill -TERM "$pid"
wait "$pid"; rc=$?
[[ $rc -eq 0 ]] || fail "SIGTERM stops it with exit 0 (got $rc): $(cat "$tmp/err")"
echo "ok"
