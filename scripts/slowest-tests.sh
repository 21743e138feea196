#!/bin/sh
# Runs every test binary of the `ci` build once, as `make test` does (on the pinned lavapipe,
# validation on, from each package's folder, libtest's default two threads here), with libtest's
# per-test times (`--report-time`, which stable libtest gives when RUSTC_BOOTSTRAP=1 is set for
# the test process alone: the build itself is untouched), and writes the 15 slowest into
# docs/testing.md between its `slowest-tests` markers. The whole log stays in
# target/test-times.log. A test's time is its wall time beside the one other test running.
set -eu
cd "$(dirname "$0")/.."
eval "$(sh scripts/lavapipe.sh --env)"
export TESSERA_VALIDATION=1
log=target/test-times.log
bins=target/test-binaries.txt
cargo test --profile ci --workspace --no-run --message-format=json 2>/dev/null | python3 -c '
import json, os, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("profile", {}).get("test") and m.get("executable"):
        print(os.path.dirname(m["manifest_path"]) + "\t" + m["executable"])
' > "$bins"
: > "$log"
while IFS="$(printf '\t')" read -r dir exe; do
    echo "== $exe" >> "$log"
    (cd "$dir" && RUSTC_BOOTSTRAP=1 "$exe" -Zunstable-options --report-time >> "$OLDPWD/$log" 2>&1) \
        || echo "slowest: $(basename "$exe") failed (see $log)"
done < "$bins"
python3 - "$log" docs/testing.md <<'EOF'
import re, sys, subprocess
log, doc = sys.argv[1], sys.argv[2]
rows, binary = [], "?"
for line in open(log, errors="replace"):
    if line.startswith("== "):
        binary = re.sub(r"-[0-9a-f]{16}$", "", line.strip().split("/")[-1])
    m = re.match(r"test (\S+) \.\.\. (ok|FAILED|ignored) <([0-9.]+)s>", line)
    if m:
        rows.append((float(m.group(3)), binary, m.group(1), m.group(2)))
rows.sort(reverse=True)
total = sum(r[0] for r in rows)
driver = subprocess.run(["sh", "-c", 'eval "$(sh scripts/lavapipe.sh --env)"; target/ci/tessera info 2>/dev/null | grep "^driver"'],
                        capture_output=True, text=True).stdout.strip()
out = ["<!-- slowest-tests: written by scripts/slowest-tests.sh; do not edit -->",
       f"The 15 slowest of {len(rows)} timed tests ({total:.0f} s of test time in all; {driver or 'driver unknown'}):", "",
       "| test | binary | seconds |", "|---|---|---:|"]
for t, b, name, status in rows[:15]:
    out.append(f"| `{name}`{'' if status == 'ok' else ' (' + status + ')'} | {b} | {t:.1f} |")
out.append("<!-- /slowest-tests -->")
text = open(doc).read()
new = "\n".join(out)
if "<!-- slowest-tests" in text:
    text = re.sub(r"<!-- slowest-tests:.*?<!-- /slowest-tests -->", lambda _: new, text, flags=re.S)
else:
    text = text.rstrip("\n") + "\n\n## The slowest tests\n\n" + new + "\n"
open(doc, "w").write(text)
print("\n".join(out))
EOF
