#!/usr/bin/env bash
# The help2man include file of one binary (tools/module.mk: `make man`):
#   man_include.sh BINARY > NAME.h2m
# For vsncal, a COMMANDS section with every subcommand's `--help` text (the
# commands as `vsncal --help` lists them); for all three, SEE ALSO.
set -euo pipefail
bin=$1
name=$(basename "$bin")
roff_pre() { # stdin -> roff no-fill text: backslashes and leading . ' escaped
  sed -e 's/\\/\\e/g' -e "s/^\\([.']\\)/\\\\\\&\\1/"
}
if [ "$name" = vsncal ]; then
  echo '[COMMANDS]'
  "$bin" --help | sed -n '/^commands:/,/^$/p' | awk 'NR > 1 && NF {print $1}' | while read -r cmd; do
    echo ".SS \"vsncal $cmd\""
    echo '.nf'
    "$bin" "$cmd" --help 2>&1 | roff_pre
    echo '.fi'
  done
fi
cat <<ROFF
[SEE ALSO]
.BR vsncal (1),
.BR vsnsim (1),
.BR vsn-edge (1).
The methods, file formats and LCM channels are described in README.md and docs/ of the source tree.
ROFF
