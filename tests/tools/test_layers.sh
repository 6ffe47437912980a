#!/usr/bin/env bash
# The layering rule of docs/architecture.md: a file of host/lib/<folder>/
# includes only headers of its own folder or of folders below it in the order
# that the document's code block states (read from there, so the rule and its
# check cannot drift apart); every folder of host/lib/ is in that order. A
# negative control: a copy with an upward include planted is refused.
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" layers
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}

checker() { # checker ROOT: one line per upward include, exit 1 if any
  python3 - "$1" <<'PY'
import os, re, sys
root = sys.argv[1]
doc = open(os.path.join(root, 'docs', 'architecture.md'), encoding='utf-8').read()
m = re.search(r'```\n(util ->[^\n]*)\n```', doc)
if not m:
    print('docs/architecture.md: no "util -> ..." layer order'); sys.exit(1)
order = [x.strip() for x in m.group(1).split('->')]
rank = {d: i for i, d in enumerate(order)}
lib = os.path.join(root, 'host', 'lib')
bad = 0
for d in sorted(os.listdir(lib)):
    if not os.path.isdir(os.path.join(lib, d)): continue
    if d not in rank:
        print('host/lib/%s/: not in the layer order of docs/architecture.md' % d); bad += 1; continue
    for f in sorted(os.listdir(os.path.join(lib, d))):
        for n, line in enumerate(open(os.path.join(lib, d, f), encoding='utf-8'), 1):
            i = re.match(r'#include "host/lib/([a-z_]+)/', line)
            if i and i.group(1) != d and rank.get(i.group(1), 1e9) > rank[d]:
                print('host/lib/%s/%s:%d: includes %s, a layer above %s' % (d, f, n, i.group(1), d))
                bad += 1
sys.exit(1 if bad else 0)
PY
}

out=$(checker "$ROOT")
rc=$?
[ -n "$out" ] && echo "$out" | sed 's/^/# /'
check "host/lib includes only its own and lower layers" test $rc -eq 0

mkdir -p "$T/root/docs" "$T/root/host/lib"
cp "$ROOT/docs/architecture.md" "$T/root/docs/"
cp -r "$ROOT/host/lib/." "$T/root/host/lib/"
echo '#include "host/lib/report/report.h"' >>"$T/root/host/lib/camera/camera.cc"
mkdir "$T/root/host/lib/misc"
out=$(checker "$T/root")
check "an upward include is found" grep -q 'camera/camera.cc:.*includes report' <<<"$out"
check "a folder outside the order is found" grep -q 'host/lib/misc/: not in the layer order' <<<"$out"
exit $fail
