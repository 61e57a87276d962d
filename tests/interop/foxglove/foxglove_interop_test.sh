#!/usr/bin/env bash
# foxglove_interop_test: recordings of `pliant record` (compression none, lz4), of
# `pliant launch --record` (zstd) and one repaired by `pliant bag check --recover` (zstd), read
# by the libraries Foxglove uses (check_recordings.mjs).
#
#   foxglove_interop_test.sh PLIANT RECORD_TEST_PUBLISHER WORK_DIR      (domain 99)
#
# Fails (never skips) when node or the npm packages are missing: tools/setup.sh installs them
# (nodejs, npm, `npm ci` in this folder).
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
pliant="$1" publisher="$2" work="$3"
domain=99

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  fastdds shm clean >/dev/null 2>&1 || true
}
trap cleanup EXIT

command -v node >/dev/null || fail "node is not installed: run tools/setup.sh (installs nodejs and npm, then 'npm ci' in $here)"
for p in $(node -p "Object.keys(require('$here/package.json').dependencies).join(' ')"); do
  want=$(node -p "require('$here/package.json').dependencies['$p']")
  [[ -f "$here/node_modules/$p/package.json" ]] ||
    fail "$here/node_modules/$p is missing: run tools/setup.sh, or 'npm ci' in $here"
  have=$(node -p "require('$here/node_modules/$p/package.json').version")
  [[ "$have" == "$want" ]] || fail "$p $have installed, package.json pins $want: run 'npm ci' in $here"
done

rm -rf "$work"
mkdir -p "$work"
t0=$(date +%s%N)

# 1. pliant record --compression none|lz4 (at the same time, each its own topics) of two
#    publishers: VectorStamped on fox/C/v0, fox/C/v1 and a 32x24 bgr8 Image on fox/C/image,
#    each waiting for the recorder before its first sample.
declare -A rec_pid
for c in none lz4; do
  timeout 30 "$pliant" record "fox/$c/v0" "fox/$c/v1" "fox/$c/image" --domain "$domain" --quiet --compression "$c" \
    -o "$work/pub_$c.mcap" >"$work/rec_$c.out" 2>&1 &
  rec_pid[$c]=$!
  pids+=("${rec_pid[$c]}")
done
for c in none lz4; do
  timeout 30 "$publisher" --domain "$domain" --topics 2 --prefix "fox/$c/v" --count 200 --rate 400 --size 96 \
    --wait-readers 10 --linger 0.3 >"$work/pub_v_$c.out" 2>&1 &
  pids+=($!)
  timeout 30 "$publisher" --domain "$domain" --topic "fox/$c/image" --image 32x24 --count 20 --rate 50 \
    --wait-readers 10 --linger 0.3 >"$work/pub_i_$c.out" 2>&1 &
  pids+=($!)
done
for p in "${pids[@]:2}"; do
  wait "$p" || fail "a publisher failed: $(cat "$work"/pub_*.out)"
done
for c in none lz4; do
  kill -INT "${rec_pid[$c]}"
  wait "${rec_pid[$c]}" || fail "pliant record --compression $c exited $?: $(cat "$work/rec_$c.out")"
done

# 2. pliant launch --record (zstd, the default) of a wall-clock deployment: the system types
#    too (status, lifecycle, launch announcement, task result).
cat >"$work/fox.xml" <<EOF
<deployment name="foxglove_interop_$$" domain="$domain">
  <component name="talker" type="test_talker"><param name="rate" value="200"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="100"/></component>
</deployment>
EOF
timeout 60 "$pliant" launch "$work/fox.xml" --record "$work/launch_zstd.mcap" --duration 20 >"$work/launch.out" 2>&1 ||
  fail "pliant launch --record exited $?: $(tail -20 "$work/launch.out")"
t_rec=$(date +%s%N)

# The launch's file cut in its last chunk (a recorder killed while writing it; the recording
# lasts seconds, a chunk reaches the file every second), repaired by bag check --recover.
node "$here/check_recordings.mjs" --cut-in-last-chunk "$work/launch_zstd.mcap" "$work/cut.mcap" ||
  fail "could not cut launch_zstd.mcap"
"$pliant" bag check --recover "$work/cut.mcap" -o "$work/recovered_zstd.mcap" >"$work/recover.out" 2>&1 ||
  fail "pliant bag check --recover: $(cat "$work/recover.out")"

for f in pub_none pub_lz4 launch_zstd recovered_zstd; do
  "$pliant" bag check "$work/$f.mcap" >"$work/check_$f.out" 2>&1 || fail "pliant bag check $f.mcap: $(cat "$work/check_$f.out")"
done

# 3. Foxglove's libraries read and decode them.
expect() { echo --count "fox/$1/v0=200" --count "fox/$1/v1=200" --count "fox/$1/image=20" --image "fox/$1/image=32x24"; }
# shellcheck disable=SC2046
node "$here/check_recordings.mjs" --pliant "$pliant" \
  --file "$work/pub_none.mcap" --compression none $(expect none) \
  --file "$work/pub_lz4.mcap" --compression lz4 $(expect lz4) \
  --file "$work/launch_zstd.mcap" --compression zstd --count pliant/task_result=1 \
  --file "$work/recovered_zstd.mcap" --compression zstd ||
  fail "check_recordings.mjs found problems (above); the files are in $work"
t_end=$(date +%s%N)
echo "recording $(((t_rec - t0) / 1000000)) ms, reading $(((t_end - t_rec) / 1000000)) ms"
rm -rf "$work"
