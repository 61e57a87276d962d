# Bash completion for the `pliant` command. Load it in a shell (or from ~/.bashrc):
#
#   source tools/completion/pliant.bash
#
# Completes sub-commands and their verbs, options, deployment files (*.xml) for check and
# launch, the `name:=` args of the deployment on the line (from `pliant check --args`),
# topic names (from `pliant topic list`), component names (from `pliant ps`), deployment
# names (stop) and parameter names (param get/set, from `pliant param list --json`).
# Live names come from the DDS domain given with --domain on the line, else $PLIANT_DOMAIN,
# else 0; each query waits PLIANT_COMPLETION_WAIT seconds (default 1) for discovery. When a
# query fails (no `pliant` on PATH, nothing running, an older pliant without --args) that
# completion offers nothing and the others still work.

# The pliant executable the line names (build/bin/pliant, ./pliant, pliant).
_pliant_exe() {
  local exe="${COMP_WORDS[0]}"
  exe="${exe/#\~/$HOME}"
  if [[ "$exe" == */* ]]; then
    [[ -x "$exe" ]] && printf '%s' "$exe"
  else
    command -v "$exe" 2>/dev/null
  fi
}

# --domain N from the line, passed on to the live queries.
_pliant_domain_args() {
  local i
  for ((i = 1; i < ${#COMP_WORDS[@]} - 1; i++)); do
    if [[ "${COMP_WORDS[i]}" == --domain ]]; then
      printf -- '--domain %s' "${COMP_WORDS[i + 1]}"
      return
    elif [[ "${COMP_WORDS[i]}" == --domain=* ]]; then
      printf -- '%s' "${COMP_WORDS[i]}"
      return
    fi
  done
}

_pliant_query() {
  local exe
  exe="$(_pliant_exe)" || return 0
  [[ -n "$exe" ]] || return 0
  # shellcheck disable=SC2046
  "$exe" "$@" $(_pliant_domain_args) --wait "${PLIANT_COMPLETION_WAIT:-1}" 2>/dev/null
}

_pliant_topics() { _pliant_query topic list | awk 'NR > 1 { print $1 }'; }
_pliant_components() { _pliant_query ps | awk 'NR > 1 { print $1 }'; }
_pliant_deployments() {
  _pliant_query ps --json | tr ',' '\n' | sed -n 's/.*"deployment":"\([^"]*\)".*/\1/p' | sort -u
}
_pliant_parameters() {
  _pliant_query param list "$1" --json | tr ',' '\n' | sed -n 's/.*"name":"\([^"]*\)".*/\1/p'
}

# The args of a deployment file as `name:=` (pliant check --args prints one unindented line
# per arg, starting with its name).
_pliant_deployment_args() {
  local exe
  exe="$(_pliant_exe)" || return 0
  [[ -n "$exe" && -r "$1" ]] || return 0
  "$exe" check --args "$1" 2>/dev/null | awk '/^[A-Za-z_][A-Za-z0-9_.\/-]*/ { print $1 ":=" }'
}

# Files ending in .$1 and directories.
_pliant_files_ext() {
  local IFS=$'\n'
  COMPREPLY+=($(compgen -f -X "!*.$1" -- "$2") $(compgen -d -S / -- "$2"))
}

_pliant_files_xml() {
  local IFS=$'\n'
  COMPREPLY+=($(compgen -f -X '!*.xml' -- "$1") $(compgen -d -S / -- "$1"))
}

_pliant() {
  local cur="${COMP_WORDS[COMP_CWORD]}"
  local prev=""
  ((COMP_CWORD > 0)) && prev="${COMP_WORDS[COMP_CWORD - 1]}"
  COMPREPLY=()
  local commands="check launch topic ps stop lifecycle param record play bag plot help"
  if ((COMP_CWORD == 1)); then
    COMPREPLY=($(compgen -W "$commands --help" -- "$cur"))
    return 0
  fi
  local command="${COMP_WORDS[1]}"
  # Option values that are files or free text.
  case "$prev" in
    --qos-file) COMPREPLY=($(compgen -f -X '!*.xml' -- "$cur") $(compgen -d -S / -- "$cur")); return 0 ;;
    -o | --record) COMPREPLY=($(compgen -f -- "$cur")); return 0 ;;
    --compression) COMPREPLY=($(compgen -W "zstd lz4 none" -- "$cur")); return 0 ;;
    --clock-mode) COMPREPLY=($(compgen -W "free lockstep ticks" -- "$cur")); return 0 ;;
    --time) COMPREPLY=($(compgen -W "stamp log" -- "$cur")); return 0 ;;
    --domain | --wait | --timeout | --count | --rate | --duration | --window | --reason | --run-id | --type | --qos | --host | \
      --ready-timeout | --exclude | --split-size | --split-duration | --queue-mb | --topics | --start | --x | --title | \
      --size | --refresh)
      return 0 ;;
    --deployment) COMPREPLY=($(compgen -W "$(_pliant_deployments)" -- "$cur")); return 0 ;;
  esac
  # Positionals before the cursor (options and their values skipped).
  local -a pos=()
  local i w
  for ((i = 2; i < COMP_CWORD; i++)); do
    w="${COMP_WORDS[i]}"
    case "$w" in
      --domain | --wait | --timeout | --count | --rate | --duration | --window | --reason | --run-id | --type | \
        --qos | --qos-file | --deployment | --host | --ready-timeout | -o | --record | --compression | --clock-mode | \
        --time | --exclude | --split-size | --split-duration | --queue-mb | --topics | --start | --x | --title | --size | \
        --refresh) ((i++)) ;;
      -*) ;;
      *) pos+=("$w") ;;
    esac
  done
  local common="--domain --wait --qos-file --help"
  case "$command" in
    check | launch)
      if [[ "$cur" == -* ]]; then
        if [[ "$command" == check ]]; then
          COMPREPLY=($(compgen -W "--args --json --verbose --help" -- "$cur"))
        else
          COMPREPLY=($(compgen -W "--duration --ready-timeout --host --run-id --allow-concurrent --json-result --clock-mode --record --help" -- "$cur"))
        fi
        return 0
      fi
      local file=""
      for w in "${pos[@]}"; do
        [[ "$w" == *.xml ]] && file="$w" && break
      done
      if [[ -z "$file" ]]; then
        _pliant_files_xml "$cur"
      elif [[ "$command" == launch && "$cur" != *:=* ]]; then
        compopt -o nospace 2>/dev/null
        COMPREPLY=($(compgen -W "$(_pliant_deployment_args "${file/#\~/$HOME}")" -- "$cur"))
      fi
      ;;
    topic)
      if ((${#pos[@]} == 0)); then
        COMPREPLY=($(compgen -W "list info echo hz bw pub" -- "$cur"))
      elif [[ "$cur" == -* ]]; then
        local opts="$common"
        case "${pos[0]}" in
          list | info) opts+=" --json" ;;
          echo) opts+=" --count --once --timeout --yaml --timestamp" ;;
          hz | bw) opts+=" --window --duration --json" ;;
          pub) opts+=" --type --count --rate --qos" ;;
        esac
        COMPREPLY=($(compgen -W "$opts" -- "$cur"))
      elif ((${#pos[@]} == 1)) && [[ "${pos[0]}" != list ]]; then
        COMPREPLY=($(compgen -W "$(_pliant_topics)" -- "$cur"))
      fi
      ;;
    ps)
      COMPREPLY=($(compgen -W "$common --json --all" -- "$cur"))
      ;;
    stop)
      if [[ "$cur" == -* ]]; then
        COMPREPLY=($(compgen -W "$common --run-id --reason --timeout --hold --release" -- "$cur"))
      elif ((${#pos[@]} == 0)); then
        COMPREPLY=($(compgen -W "$(_pliant_deployments)" -- "$cur"))
      fi
      ;;
    lifecycle)
      if [[ "$cur" == -* ]]; then
        COMPREPLY=($(compgen -W "$common --deployment --timeout" -- "$cur"))
      elif ((${#pos[@]} == 0)); then
        COMPREPLY=($(compgen -W "$(_pliant_components)" -- "$cur"))
      elif ((${#pos[@]} == 1)); then
        COMPREPLY=($(compgen -W "get configure activate deactivate shutdown" -- "$cur"))
      fi
      ;;
    param)
      if [[ "$cur" == -* ]]; then
        COMPREPLY=($(compgen -W "$common --deployment --timeout --json" -- "$cur"))
      elif ((${#pos[@]} == 0)); then
        COMPREPLY=($(compgen -W "list get set" -- "$cur"))
      elif ((${#pos[@]} == 1)); then
        COMPREPLY=($(compgen -W "$(_pliant_components)" -- "$cur"))
      elif ((${#pos[@]} == 2)) && [[ "${pos[0]}" == get || "${pos[0]}" == set ]]; then
        COMPREPLY=($(compgen -W "$(_pliant_parameters "${pos[1]}")" -- "$cur"))
      fi
      ;;
    record)
      if [[ "$cur" == -* ]]; then
        COMPREPLY=($(compgen -W "$common -o --all --exclude --duration --split-size --split-duration --compression --queue-mb --quiet" -- "$cur"))
      else
        COMPREPLY=($(compgen -W "$(_pliant_topics)" -- "$cur"))
      fi
      ;;
    play)
      if [[ "$cur" == -* ]]; then
        COMPREPLY=($(compgen -W "$common --rate --loop --topics --start --clock --quiet" -- "$cur"))
      elif ((${#pos[@]} == 0)); then
        _pliant_files_ext mcap "$cur"
      fi
      ;;
    bag)
      if ((${#pos[@]} == 0)); then
        COMPREPLY=($(compgen -W "info check" -- "$cur"))
      elif [[ "$cur" == -* ]]; then
        [[ "${pos[0]}" == check ]] && COMPREPLY=($(compgen -W "--recover -o --compression --help" -- "$cur"))
      elif ((${#pos[@]} == 1)); then
        _pliant_files_ext mcap "$cur"
      fi
      ;;
    plot)
      if [[ "$cur" == -* ]]; then
        COMPREPLY=($(compgen -W "-o --x --time --title --size --start --live --duration --refresh --count --domain --help" -- "$cur"))
      elif ((${#pos[@]} == 0)); then
        _pliant_files_ext mcap "$cur"
      fi
      ;;
    help) ;;
  esac
  return 0
}

complete -F _pliant pliant
