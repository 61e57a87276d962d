#!/usr/bin/env bash
# Shared set-up of tools/run and tools/test: install the missing Debian packages (as root on
# a fresh Debian 12), configure once, build incrementally. Sourced, not executed.
set -euo pipefail

PLIANT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PLIANT_BUILD="${PLIANT_BUILD:-$PLIANT_ROOT/build}"
export PLIANT_SOURCE_DIR="$PLIANT_ROOT"

PLIANT_PACKAGES=(
  build-essential cmake ninja-build pkg-config default-jre-headless
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev libopencv-dev libopencv-contrib-dev libompl-dev libceres-dev
  libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev libtinyxml2-dev nlohmann-json3-dev
  cyclonedds-tools cyclonedds-dev libxml2-utils
  libplplot-dev plplot-driver-cairo
  libzstd-dev liblz4-dev zlib1g-dev
)

say() { printf '\033[1m==> %s\033[0m\n' "$*"; }

missing=()
for p in "${PLIANT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  say "installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The Foxglove interop test (tests/interop/foxglove): node, npm and the npm packages it pins
# (package-lock.json), installed once; no network once they match the lock file.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  say "installing nodejs and npm (tests/interop/foxglove)"
  if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
PLIANT_FOXGLOVE="$PLIANT_ROOT/tests/interop/foxglove"
if ! cmp -s "$PLIANT_FOXGLOVE/package-lock.json" "$PLIANT_FOXGLOVE/node_modules/.pliant-lock.json"; then
  say "npm ci in tests/interop/foxglove (the MCAP libraries Foxglove uses)"
  if (cd "$PLIANT_FOXGLOVE" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error >/dev/null); then
    cp "$PLIANT_FOXGLOVE/package-lock.json" "$PLIANT_FOXGLOVE/node_modules/.pliant-lock.json"
  else
    say "warning: npm ci failed (offline?): foxglove_interop_test fails until it has run"
  fi
fi

if [[ ! -f "$PLIANT_BUILD/build.ninja" ]]; then
  say "configuring $PLIANT_BUILD"
  cmake -S "$PLIANT_ROOT" -B "$PLIANT_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
say "building (incremental)"
cmake --build "$PLIANT_BUILD" -- -j"$(nproc)"
