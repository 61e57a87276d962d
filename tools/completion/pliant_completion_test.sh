#!/usr/bin/env bash
# ctest: tools/completion/pliant.bash completes what its header promises. Sources it in a
# non-interactive bash, sets COMP_WORDS/COMP_CWORD as readline would, calls _pliant and checks
# COMPREPLY. Usage: pliant_completion_test.sh <path to the pliant executable> <empty DDS domain>
set -u
script_dir="$(cd "$(dirname "$0")" && pwd)"
pliant="$1"
empty_domain="$2"
# shellcheck source=pliant.bash
source "$script_dir/pliant.bash"
failures=0

# complete WORDS... : runs the completion with the cursor on the last word.
complete_words() {
  COMP_WORDS=("$@")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  COMPREPLY=()
  _pliant
  printf '%s\n' "${COMPREPLY[@]}"
}
expect_has() {  # expect_has "<description>" "<expected item>" WORDS...
  local what="$1" item="$2"
  shift 2
  if ! complete_words "$@" | grep -qxF -- "$item"; then
    echo "FAIL: $what: '$item' not offered for: $*"
    echo "  offered: $(complete_words "$@" | tr '\n' ' ')"
    failures=$((failures + 1))
  fi
}
expect_not() {
  local what="$1" item="$2"
  shift 2
  if complete_words "$@" | grep -qxF -- "$item"; then
    echo "FAIL: $what: '$item' offered for: $*"
    failures=$((failures + 1))
  fi
}
expect_empty() {
  local what="$1"
  shift
  local got
  got="$(complete_words "$@")"
  if [[ -n "$got" ]]; then
    echo "FAIL: $what: expected nothing for: $*; offered: $(tr '\n' ' ' <<<"$got")"
    failures=$((failures + 1))
  fi
}

[[ "$(complete -p pliant 2>/dev/null)" == "complete -F _pliant pliant" ]] || {
  echo "FAIL: sourcing does not register the completion: $(complete -p pliant 2>&1)"
  failures=$((failures + 1))
}

# Sub-commands and their verbs.
for c in check launch topic ps stop lifecycle param record play bag plot; do expect_has "sub-command" "$c" "$pliant" ""; done
expect_has "prefix" "param" "$pliant" "pa"
expect_not "prefix" "ps" "$pliant" "pa"
for v in list info echo hz bw pub; do expect_has "topic verb" "$v" "$pliant" topic ""; done
for v in get configure activate deactivate shutdown; do
  expect_has "lifecycle verb" "$v" "$pliant" lifecycle talker ""
done
for v in list get set; do expect_has "param verb" "$v" "$pliant" param ""; done
expect_has "options" "--rate" "$pliant" topic pub chatter "{}" "--r"
expect_has "options" "--hold" "$pliant" stop "--h"
expect_has "options" "--allow-concurrent" "$pliant" launch "--a"

# Deployment files: *.xml and directories, nothing else.
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/sub"
touch "$tmp/notes.txt"
cat >"$tmp/demo.xml" <<'XML'
<deployment name="demo" domain="0">
  <arg name="rate" default="20" doc="talker rate"/>
  <arg name="expect" default="5"/>
  <component name="talker" type="test_talker"><param name="rate" value="$(arg rate)"/></component>
  <component name="listener" type="test_listener"><param name="expect" value="$(arg expect)"/></component>
</deployment>
XML
expect_has "deployment file" "$tmp/demo.xml" "$pliant" check "$tmp/"
expect_has "directory" "$tmp/sub/" "$pliant" launch "$tmp/"
expect_not "not a deployment" "$tmp/notes.txt" "$pliant" launch "$tmp/"
# name:= args of the deployment on the line (pliant check --args).
expect_has "deployment arg" "rate:=" "$pliant" launch "$tmp/demo.xml" ""
expect_has "deployment arg" "expect:=" "$pliant" launch "$tmp/demo.xml" "--duration" "5" "e"
expect_not "deployment arg prefix" "rate:=" "$pliant" launch "$tmp/demo.xml" "e"
expect_empty "arg value" "$pliant" launch "$tmp/demo.xml" "rate:="
# Recordings: *.mcap files for play, bag and plot; bag's verbs; record's and launch's options.
touch "$tmp/run.mcap"
expect_has "recording" "$tmp/run.mcap" "$pliant" play "$tmp/"
expect_not "not a recording" "$tmp/demo.xml" "$pliant" play "$tmp/"
for v in info check; do expect_has "bag verb" "$v" "$pliant" bag ""; done
expect_has "recording" "$tmp/run.mcap" "$pliant" bag check "$tmp/"
expect_has "options" "--recover" "$pliant" bag check "$tmp/run.mcap" "--r"
expect_has "recording" "$tmp/run.mcap" "$pliant" plot "$tmp/"
expect_has "options" "--split-size" "$pliant" record "--sp"
expect_has "compression" "lz4" "$pliant" record --compression ""
expect_has "options" "--record" "$pliant" launch "--rec"
expect_has "clock mode" "lockstep" "$pliant" launch "$tmp/demo.xml" --clock-mode ""

# Live names degrade to nothing (and quickly) when nothing runs on the domain, or when the
# executable is not there; the static completions still work then.
export PLIANT_COMPLETION_WAIT=0.3
expect_empty "no topics" "$pliant" topic echo --domain "$empty_domain" ""
expect_empty "no components" "$pliant" lifecycle --domain "$empty_domain" ""
expect_empty "no executable" /nonexistent/pliant topic echo ""
expect_has "no executable: verbs still" "pub" /nonexistent/pliant topic ""
expect_empty "old pliant without --args" /nonexistent/pliant launch "$tmp/demo.xml" ""

if ((failures > 0)); then
  echo "$failures completion check(s) failed"
  exit 1
fi
echo "all completion checks passed"
