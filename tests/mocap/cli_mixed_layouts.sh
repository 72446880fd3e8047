#!/bin/sh
# tests/mocap/cli_mixed_layouts.sh: the CLI tests of MVN streams as every MVN version sends them (issue 14):
# `prescient mocap-stream --mvn-layout mixed` (the legacy header, 28-item joint angles, finger parts, frame by frame)
# into `prescient mocap-receive` (receive) or `prescient operator --mvn-listen` (operator); prints the receiver's
# counts (receive) or the operator summary's JSON on one line (operator), for ctest's regular expressions.
# Every port is ephemeral, read back from the listener's first line: the test runs beside any other test run.
# usage: cli_mixed_layouts.sh receive|operator PRESCIENT DATA_DIR OUT_DIR
set -u
mode=$1 prescient=$2 data=$3 out=$4
mkdir -p "$out"
tmp=$(mktemp -d "$out/mixed_layouts.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# the port a listener names on its stderr ("... PATTERN 127.0.0.1:PORT ..."), waiting 5 s at most
port_of() {
  i=0
  while [ "$i" -lt 50 ]; do
    p=$(sed -n "s/.*$2 127\.0\.0\.1:\([0-9][0-9]*\).*/\1/p" "$1" | head -n 1)
    if [ -n "$p" ] && [ "$p" != 0 ]; then echo "$p"; return 0; fi
    sleep 0.1
    i=$((i + 1))
  done
  return 1
}

stream() {
  port=$1
  shift
  "$prescient" mocap-stream "$data/putaside_box/p7.csv" --joints "$data/putaside_box/7.csv" --to "127.0.0.1:$port" \
    --mvn-layout mixed --quiet "$@" >/dev/null
}

case "$mode" in
  receive)
    "$prescient" mocap-receive --port 0 --bind 127.0.0.1 --expect-joints --timeout 4 --quiet --max-logs-per-s 0 \
      >"$tmp/out" 2>"$tmp/err" &
    receiver=$!
    port=$(port_of "$tmp/err" "listening on") || { cat "$tmp/err"; kill "$receiver"; exit 1; }
    stream "$port" --speed 20  # the receiver stops 4 s after the last datagram (a loaded machine starts slowly)
    wait "$receiver"
    cat "$tmp/out"
    ;;
  operator)
    # the operator stops 1 s after its first frame; should none come, SIGINT stops it after 20 s
    timeout -s INT 20 "$prescient" operator --mvn-listen 127.0.0.1:0 --relay 127.0.0.1:9 --listen 127.0.0.1:0 \
      --duration 1 --mvn-timeout 1 --tail-s 0 --out "$tmp/op" --quiet >/dev/null 2>"$tmp/err" &
    operator=$!
    port=$(port_of "$tmp/err" "live MVN input on") || { cat "$tmp/err"; kill -INT "$operator"; exit 1; }
    stream "$port" --frames 90
    wait "$operator"
    tr -d ' \n' <"$tmp/op/operator_summary.json"
    echo
    ;;
  *)
    echo "usage: cli_mixed_layouts.sh receive|operator PRESCIENT DATA_DIR OUT_DIR"
    exit 2
    ;;
esac
