# Bash completion for holefill: command names, then each command's flags,
# read from the binary's own --help (so they never drift from the code);
# files otherwise. Installed to share/bash-completion/completions/holefill;
# to try it from a checkout: source completions/holefill.bash
_holefill() {
  local cur="${COMP_WORDS[COMP_CWORD]}" cmd="" word
  for word in "${COMP_WORDS[@]:1:COMP_CWORD-1}"; do
    case "$word" in -*) ;; *) cmd="$word"; break ;; esac
  done
  if [[ -z "$cmd" ]]; then
    if [[ "$cur" == -* ]]; then
      COMPREPLY=($(compgen -W "--help --version --quiet" -- "$cur"))
    else
      local commands
      commands=$("${COMP_WORDS[0]}" --help 2>/dev/null | awk '/^Subcommands:/ {on = 1; next} on && /^  [a-z]/ {print $1}')
      COMPREPLY=($(compgen -W "$commands" -- "$cur"))
    fi
    return
  fi
  if [[ "$cur" == -* ]]; then
    local flags
    flags=$("${COMP_WORDS[0]}" "$cmd" --help 2>/dev/null | grep -oE '^ +-[-a-zA-Z0-9,]+' | tr ',' '\n' | tr -d ' ')
    COMPREPLY=($(compgen -W "$flags --quiet" -- "$cur"))
    return
  fi
  COMPREPLY=($(compgen -f -- "$cur"))
  compopt -o filenames 2>/dev/null
}
complete -F _holefill holefill
