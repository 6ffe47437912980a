#!/usr/bin/env bash
# The man pages of vsncal, vsnsim and vsn-edge (`make man`, help2man from the
# --help texts, into build/man/man1/; `make test` builds them): each renders
# with `man -l` without a groff warning, carries the binary's --version
# string, and names every option of its --help; vsncal's has a section for
# every subcommand `vsncal --help` lists, with that command's options.
# A negative control checks that a page missing a subcommand is caught.
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" man_pages
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
BIN=${VSN_RELEASE_BIN:-$ROOT/build/bin}
MAN=$ROOT/build/man/man1

render() { MANWIDTH=200 man --warnings -l "$1" 2>"$T/warn" | col -b; }
options_of() { grep -oE '(^|[ ,(|])--[a-z][a-z0-9-]*' | sed 's/^[ ,(|]//' | sort -u; }
# covers PAGE_TEXT BIN [CMD]: every option of BIN [CMD] --help is in PAGE_TEXT
covers() {
  local text=$1 miss=""
  shift
  for o in $("$@" --help 2>&1 | options_of); do
    grep -qF -- "$o" "$text" || miss+=" $o"
  done
  [ -z "$miss" ] || { echo "# missing:$miss"; return 1; }
}
commands() { "$BIN/vsncal" --help | sed -n '/^commands:/,/^$/p' | awk 'NR > 1 && NF {print $1}'; }
has_sections() { # has_sections PAGE_TEXT: a "vsncal CMD" heading for every command
  local miss=""
  for c in $(commands); do grep -qE "^ *vsncal $c\$" "$1" || miss+=" $c"; done
  [ -z "$miss" ] || { echo "# no section:$miss"; return 1; }
}

for b in vsncal vsnsim vsn-edge; do
  page=$MAN/$b.1
  if [ ! -s "$page" ] || [ "$page" -ot "$BIN/$b" ]; then
    notok "$b.1: $page missing or older than $BIN/$b (run make man)"
    continue
  fi
  render "$page" >"$T/$b.txt"
  check "$b.1 renders with man -l, no warning" test -s "$T/$b.txt" -a ! -s "$T/warn"
  check "$b.1 NAME line" grep -qE "^ *$b - " "$T/$b.txt"
  v=$("$BIN/$b" --version | head -1 | sed "s/^$b //")
  check "$b.1 carries the version '$v'" grep -qF -- "$v" "$T/$b.txt"
  check "$b.1 names every option of $b --help" covers "$T/$b.txt" "$BIN/$b"
done

if [ -s "$T/vsncal.txt" ]; then
  n=$(commands | wc -l)
  check "vsncal.1: a section for each of the $n subcommands" has_sections "$T/vsncal.txt"
  miss=""
  for c in $(commands); do covers "$T/vsncal.txt" "$BIN/vsncal" "$c" >/dev/null || miss+=" $c"; done
  check "vsncal.1: every subcommand's options${miss:+ (missing in:$miss)}" test -z "$miss"
  # negative control: the page without the calibrate section
  awk '/^ *vsncal calibrate$/ {skip = 1; next} /^ *vsncal [a-z]+$/ {skip = 0} !skip' \
    "$T/vsncal.txt" >"$T/cut.txt"
  if has_sections "$T/cut.txt" >/dev/null; then notok "negative control: a missing section is caught"
  else ok "negative control: a missing section is caught"; fi
fi
exit $fail
