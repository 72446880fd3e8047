#!/usr/bin/env bash
# scripts/mvn_side_by_side.sh: prescient's MVN stream side by side with Xsens' own parser, both ways (docs/mocap.md).
#
#   scripts/mvn_side_by_side.sh XSENS_COPY [PRESCIENT_BINARY]
#
# XSENS_COPY: a copy of Xsens' xsens_mvn_ros2 ROS 2 driver (public, Unlicense for its xsens_mvn_sdk), fetched
# beside the project: its work tree, its git directory (a bare mirror: HEAD is read), or its xsens_mvn_sdk folder.
# Nothing of it is copied into the project: its parsing classes are built, without ROS, in a temporary folder with
# the harness scripts/mvn_side_by_side.cpp, which knows nothing of prescient.
# PRESCIENT_BINARY: the `prescient` CLI (default: build-h14/prescient, then build/prescient).
#
#   1. our stream -> their parser: `prescient mocap-stream` plays recordings 1-7 of data/putaside_box (pose and
#      joint angles, x10 speed) to the harness, which decodes every datagram with Xsens' ParserManager and forwards
#      it to `prescient mocap-receive`; the two decodings are compared value by value, and the time codes checked
#      to be ms since the start of the recording.
#   2. datagrams their parser reads -> our receiver: the harness writes samples in every layout MVN versions send
#      (current, 28 joint-angle items, the legacy header, both together, a finger part after the sample's other
#      messages, props right after a legacy body, time codes since midnight, and all of them mixed; pose, joint
#      angles and centre of mass), checks that Xsens' parser reads each
#      datagram as meant, sends them to `prescient mocap-receive`, and compares again.
# Exit status 0 when every comparison holds. Loopback only; ports 47411-47412 (MVN_SIDE_BY_SIDE_PORT to move them).
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
copy=${1:?usage: scripts/mvn_side_by_side.sh XSENS_COPY [PRESCIENT_BINARY]}
prescient=${2:-}
if [ -z "$prescient" ]; then
  for candidate in "$here/build-h14/prescient" "$here/build/prescient"; do
    if [ -x "$candidate" ]; then prescient=$candidate; break; fi
  done
fi
[ -x "$prescient" ] || { echo "no prescient binary (give it as the second argument)"; exit 2; }
port=${MVN_SIDE_BY_SIDE_PORT:-47411}
forward=$((port + 1))

work=$(mktemp -d "${TMPDIR:-/tmp}/mvn-side-by-side.XXXXXX")
trap 'rm -rf "$work"' EXIT

# their SDK, from whichever form the copy has
sdk=$work/xsens_mvn_sdk
if [ -d "$copy/include/xsens_mvn_sdk" ]; then
  cp -r "$copy" "$sdk"
elif [ -d "$copy/src/deps/xsens_mvn_sdk" ]; then
  cp -r "$copy/src/deps/xsens_mvn_sdk" "$sdk"
elif git --git-dir="$copy" rev-parse --verify -q HEAD >/dev/null; then
  git --git-dir="$copy" archive HEAD src/deps/xsens_mvn_sdk 2>"$work/archive.log" | tar -x -C "$work"
  mv "$work/src/deps/xsens_mvn_sdk" "$sdk"
  echo "xsens copy: $(git --git-dir="$copy" log -1 --format='%h %cs' HEAD)"
else
  echo "no xsens_mvn_sdk in $copy"; exit 2
fi

# their parsing classes (all of ParserManager's, no ROS), and the harness; their own warnings are theirs
echo "building Xsens' parser ($(ls "$sdk"/src/*.cpp | wc -l) sources) and the harness in $work"
g++ -std=c++17 -O1 -w -I"$sdk/include" -I/usr/include/eigen3 "$sdk"/src/*.cpp "$here/scripts/mvn_side_by_side.cpp" \
  -o "$work/harness"
h=$work/harness
data=$here/data/putaside_box

status=0
total_sent=0
total_identical=0
total_frames=0
summary() { grep -E "^$2=" "$1" | head -1 | cut -d= -f2; }

echo "== 1. prescient mocap-stream -> Xsens' parser (and on to prescient mocap-receive)"
for i in 1 2 3 4 5 6 7; do
  "$h" listen "$port" "$forward" 1.0 "$work/theirs_$i.csv" >"$work/listen_$i.txt" &
  listener=$!
  "$prescient" mocap-receive --port "$forward" --bind 127.0.0.1 --expect-joints --timeout 1.5 --quiet \
    --max-logs-per-s 0 --out "$work/ours_$i.csv" >"$work/receive_$i.txt" 2>/dev/null &
  receiver=$!
  sleep 0.3
  "$prescient" mocap-stream "$data/p$i.csv" --joints "$data/$i.csv" --to "127.0.0.1:$port" --speed 10 --quiet \
    >"$work/stream_$i.txt" 2>/dev/null
  wait "$listener" || true
  wait "$receiver" || true
  if "$h" compare "$work/theirs_$i.csv" "$work/ours_$i.csv" since-start >"$work/compare_$i.txt"; then ok=ok; else
    ok=FAILED; status=1; fi
  sent=$(summary "$work/stream_$i.txt" datagrams)
  read_by_xsens=$(summary "$work/listen_$i.txt" xsens_datagrams)
  printf '  p%s: sent %s datagrams, Xsens read %s; %s frames in prescient, %s identical (%s of %s values), ' \
    "$i" "$sent" "$read_by_xsens" "$(summary "$work/compare_$i.txt" prescient_frames)" \
    "$(summary "$work/compare_$i.txt" identical_frames)" "$(summary "$work/compare_$i.txt" values_identical)" \
    "$(summary "$work/compare_$i.txt" values_compared)"
  printf 'time codes since start %s: %s\n' "$(summary "$work/compare_$i.txt" time_codes_since_start)" "$ok"
  total_sent=$((total_sent + sent))
  total_frames=$((total_frames + $(summary "$work/compare_$i.txt" prescient_frames)))
  total_identical=$((total_identical + $(summary "$work/compare_$i.txt" identical_frames)))
done
echo "  total: $total_sent datagrams, $total_frames frames, $total_identical decoded identically"

echo "== 2. datagrams Xsens' parser reads -> prescient mocap-receive"
frames=120
total_sent=0
total_meant=0
total_frames=0
total_identical=0
for layout in current ergonomic-joints legacy-header legacy-ergonomic finger-part legacy-props time-of-day mixed; do
  "$prescient" mocap-receive --port "$forward" --bind 127.0.0.1 --expect-joints --expect-com --timeout 1.0 \
    --quiet --max-logs-per-s 0 --out "$work/ours_$layout.csv" >"$work/receive_$layout.txt" 2>/dev/null &
  receiver=$!
  sleep 0.3
  "$h" send "$layout" "$frames" "$forward" "$work/theirs_$layout.csv" >"$work/send_$layout.txt" || status=1
  wait "$receiver" || true
  if "$h" compare "$work/theirs_$layout.csv" "$work/ours_$layout.csv" >"$work/compare_$layout.txt"; then ok=ok; else
    ok=FAILED; status=1; fi
  r=$work/receive_$layout.txt
  printf '  %-17s sent %s, Xsens read %s as meant; prescient: %s accepted, %s rejected, header %s, %s parts after ' \
    "$layout" "$(summary "$work/send_$layout.txt" sent_datagrams)" "$(summary "$work/send_$layout.txt" xsens_read_as_meant)" \
    "$(summary "$r" accepted)" "$(summary "$r" rejected)" "$(summary "$r" header_layouts)" "$(summary "$r" parts_after_frame)"
  printf 'frame, %s items skipped; %s frames, %s identical: %s\n' "$(summary "$r" items_skipped)" \
    "$(summary "$work/compare_$layout.txt" prescient_frames)" "$(summary "$work/compare_$layout.txt" identical_frames)" "$ok"
  total_sent=$((total_sent + $(summary "$work/send_$layout.txt" sent_datagrams)))
  total_meant=$((total_meant + $(summary "$work/send_$layout.txt" xsens_read_as_meant)))
  total_frames=$((total_frames + $(summary "$work/compare_$layout.txt" prescient_frames)))
  total_identical=$((total_identical + $(summary "$work/compare_$layout.txt" identical_frames)))
done
echo "  total: $total_sent datagrams ($total_meant read as meant by Xsens' parser), $total_frames frames, $total_identical decoded identically"
[ "$status" -eq 0 ] && echo "side by side: ok" || echo "side by side: FAILED (files in $work kept)"
[ "$status" -eq 0 ] || trap - EXIT
exit "$status"
