#!/usr/bin/env bash
# README.md and docs/*.md: every relative link resolves (file, and #anchor to
# a heading of that file), and every repository path they name in backticks
# (`host/...`, `edge/...`, `proto/...`, `tests/...`, `tools/...`, `docs/...`)
# exists (host/lib/ by its layer folder: `host/lib/calib/pairwise.h`). A name
# without its extension (a test binary, `tests/host/test_track`) matches its
# source; {a,b} is expanded; names with <, *, NNNN or ... are patterns, skipped.
# A negative control checks that a broken link and a missing path are found.
. "${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}/tests/tap_lib.sh" docs_links
ROOT=${VSN_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}

checker() { # checker ROOT FILE... : prints one line per problem, exit 1 if any
  python3 - "$@" <<'PY'
import os, re, sys
root, files = sys.argv[1], sys.argv[2:]
def slug(h):
    h = re.sub(r'[`*_]', '', h.strip().lower())
    h = re.sub(r'[^\w\- ]', '', h)
    return h.replace(' ', '-')
def anchors(path):
    out, code = set(), False
    for line in open(path, encoding='utf-8'):
        if line.startswith('```'): code = not code
        m = None if code else re.match(r'#+ (.*)', line)
        if m: out.add(slug(m.group(1)))
    return out
def expand(p):
    m = re.search(r'\{([^{}]*)\}', p)
    if not m: return [p]
    return [q for alt in m.group(1).split(',') for q in expand(p[:m.start()] + alt + p[m.end():])]
def path_exists(p):
    p = p.rstrip('/.,:;')
    full = os.path.join(root, p)
    return any(os.path.exists(full + e) for e in ('', '.c', '.cc', '.sh', '.h'))
problems = 0
for f in files:
    text = open(f, encoding='utf-8').read()
    base = os.path.dirname(f)
    # links [text](target), not inside code spans
    for m in re.finditer(r'\]\(([^)\s]+)\)', re.sub(r'`[^`\n]*`', '', text)):
        t = m.group(1)
        if re.match(r'[a-z]+:', t): continue          # http:, mailto:
        path, _, frag = t.partition('#')
        target = os.path.normpath(os.path.join(base, path)) if path else f
        if not os.path.exists(target):
            print(f'{f}: link {t}: no such file'); problems += 1; continue
        if frag and target.endswith('.md') and frag not in anchors(target):
            print(f'{f}: link {t}: no heading #{frag}'); problems += 1
    for m in re.finditer(r'`([^`\n]+)`', text):
        for word in m.group(1).split():
            if not re.match(r'(host|edge|proto|tests|tools|docs)/[\w./{},+-]*$', word): continue
            if re.search(r'[<*]|NNNN|\.\.\.|XXXX', word): continue
            for p in expand(word):
                if not path_exists(p):
                    print(f'{f}: `{p}`: no such file in the repository'); problems += 1
sys.exit(1 if problems else 0)
PY
}

docs=("$ROOT/README.md" "$ROOT"/docs/*.md)
check "docs: README.md and ${#docs[@]} files under docs/ exist" test -f "$ROOT/docs/architecture.md"
if out=$(checker "$ROOT" "${docs[@]}" 2>&1); then
  ok "every link and named path of README.md and docs/ resolves"
else
  printf '%s\n' "$out" | sed 's/^/# /'
  notok "every link and named path of README.md and docs/ resolves"
fi

# Negative control: a copy with a broken link, a wrong anchor and a missing path.
mkdir -p "$T/docs"
printf '# A\n\n## Real heading\n\n[ok](#real-heading) [bad](missing.md) [anchor](#no-such)\n`tests/host/test_no_such_thing.cc` `host/lib/no_such.h` `host/lib/pairwise.h` `host/lib/calib/pairwise.h`\n' >"$T/docs/a.md"
out=$(checker "$ROOT" "$T/docs/a.md" 2>&1)
n=$(printf '%s\n' "$out" | grep -c .)
check "negative control: 5 problems found (got $n)" test "$n" -eq 5

exit $fail
