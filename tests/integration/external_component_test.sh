#!/usr/bin/env bash
# Out-of-tree use (issue 13 §6): installs this build into a fresh prefix, builds
# examples/external_component against the installed tree only (find_package(pliant), its own
# IDL including pliant's common.idl), and launches its two components next to the shipped
# contour_file with the installed `pliant launch`. Passes when the run's result line shows
# the arc of examples/external_component/data/arc.txt went contour_file -> contour_smoother
# -> smoothing_report with the moving average's analytic inward shift.
#
#   external_component_test.sh <pliant build dir> <pliant source dir> <DDS domain>
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
domain=$3
work="$build/external_component_test"
prefix="$work/prefix"
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAILED: $*" >&2; exit 1; }
step() { echo "== $*"; }

step "install $build into $prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log" || { tail -20 "$work/install.log"; fail "cmake --install"; }
for f in bin/pliant bin/contour_file lib/cmake/pliant/pliantConfig.cmake lib/cmake/pliant/pliantConfigVersion.cmake \
         lib/cmake/pliant/pliantTargets.cmake share/pliant/idl/common.idl share/pliant/profiles/pliant_qos.xml \
         include/pliant/runtime/main.hpp include/pliant/generated/pliant/idl/dlo_traits.hpp; do
  [[ -e "$prefix/$f" ]] || fail "the installed tree lacks $f"
done
# Test fixtures are no part of the installed tree.
[[ ! -e "$prefix/bin/test_talker" ]] || fail "test component test_talker was installed"

step "configure and build examples/external_component against $prefix"
# The example's build must see the installed pliant only: no source tree, no pliant build dir.
cmake -S "$src/examples/external_component" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON > "$work/configure.log" 2>&1 \
  || { cat "$work/configure.log"; fail "configure of the example"; }
cmake --build "$work/build" -- -j2 > "$work/build.log" 2>&1 || { tail -40 "$work/build.log"; fail "build of the example"; }
if grep -E -- "(-I|-isystem )($src/(components|idl)|$build/idl/)" "$work/build/compile_commands.json"; then
  fail "the example compiled against pliant's source or build tree, not the installed one"
fi

export PLIANT_COMPONENT_PATH="$work/build/bin"
step "pliant check (installed) of the example's deployment"
"$prefix/bin/pliant" check "$work/build/smoothing.xml" domain:="$domain" || fail "pliant check"

step "pliant launch (installed), domain $domain"
set +e
timeout 90 "$prefix/bin/pliant" launch "$work/build/smoothing.xml" domain:="$domain" --duration 40 > "$work/launch.log" 2>&1
rc=$?
set -e
cat "$work/launch.log"
[[ $rc -eq 0 ]] || fail "pliant launch exited $rc"
line=$(grep -E "result: success" "$work/launch.log" | tail -1) || fail "no success result line"
field() { sed -nE "s/.* $1=([^ ]+).*/\1/p" <<<"$line"; }
[[ "$(field received)" == 1 ]] || fail "received=$(field received), expected 1"
[[ "$(field points)" == 100 ]] || fail "points=$(field points), expected 100"
[[ "$(field window)" == 9 ]] || fail "window=$(field window), expected 9"
# 100 points equally spaced along a 140 deg arc of radius 200 px: a centred 9-point average
# moves every interior point inward by R (1 - (1/9) sum_{k=-4..4} cos(k d)), d = 140 deg / 99
# (0.4066 px). Resampling the 400-point polyline puts the points on chords 0.001 px inside
# the arc: 1 % covers that; a garbled sample, a wrong window or an unsmoothed contour do not.
awk -v got="$(field mean_shift_px)" 'BEGIN {
  pi = atan2(0, -1); r = 200; d = 140 * pi / 180 / 99; s = 0
  for (k = -4; k <= 4; ++k) s += cos(k * d)
  want = r * (1 - s / 9)
  printf "mean_shift_px: %g, expected %g (1 %%)\n", got, want
  exit !(got > 0.99 * want && got < 1.01 * want)
}' || fail "mean_shift_px out of bounds"
echo "PASSED"
