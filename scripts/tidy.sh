#!/usr/bin/env bash
# Runs Debian 12's clang-tidy 14 (checks in .clang-tidy) over every lib/ and cmd/ source of
# $BUILD_DIR/compile_commands.json (default build/: run scripts/bootstrap.sh first), with the
# diagnostics of lib/ and cmd/ headers. Prints every finding and exits 1 if there is any (a
# clang compiler warning counts too). The database holds GCC's command lines: clang reads them
# as they are, except GCC's own warning names (#pragma GCC diagnostic ignored
# "-Wmaybe-uninitialized"), which -Wno-unknown-warning-option accepts.
# Arguments (optional): folders or files under lib/ or cmd/ to check alone (scripts/tidy.sh
# lib/optics). Environment: BUILD_DIR, CLANG_TIDY (default clang-tidy), TIDY_JOBS (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
build=${BUILD_DIR:-build}
db=$build/compile_commands.json
ct=${CLANG_TIDY:-clang-tidy}
jobs=${TIDY_JOBS:-2}

[ -f "$db" ] || { echo "tidy: no $db (scripts/bootstrap.sh makes it)" >&2; exit 1; }
version=$("$ct" --version) || { echo "tidy: $ct not found" >&2; exit 1; }
if ! [[ $version =~ version\ 14\. ]]; then
  echo "tidy: $ct is not clang-tidy 14 ($version)" >&2
  exit 1
fi

# The database's lib/ and cmd/ sources, once each.
mapfile -t files < <(python3 - "$db" "$root" "$@" <<'PY'
import json, os, sys
db, root, only = sys.argv[1], sys.argv[2], [os.path.normpath(a) for a in sys.argv[3:]]
seen = set()
for e in json.load(open(db)):
    f = os.path.normpath(os.path.join(e["directory"], e["file"]))
    rel = os.path.relpath(f, root)
    if rel.split(os.sep)[0] not in ("lib", "cmd"):
        continue
    if only and not any(rel == o or rel.startswith(o + os.sep) for o in only):
        continue
    seen.add(f)
print("\n".join(sorted(seen)))
PY
)
((${#files[@]})) || { echo "tidy: no lib/ or cmd/ source in $db" >&2; exit 1; }

filter="^$(printf '%s' "$root" | sed 's/[][\.*^$+?(){}|]/\\&/g')/(lib|cmd)/"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "tidy: ${#files[@]} files, $jobs at a time" >&2
# One log per file (a file's diagnostics stay together), joined in file order below.
printf '%s\n' "${files[@]}" | nl -nrz -w4 -s' ' | xargs -P "$jobs" -L1 sh -c \
  '"$0" -p "$1" --quiet --header-filter="$2" --extra-arg=-Wno-unknown-warning-option "$5" \
     > "$3/$4.log" 2>&1 || echo "$5" > "$3/$4.failed"' "$ct" "$build" "$filter" "$out"

# A header's diagnostics come once per file that includes it: each finding is printed once.
cat "$out"/*.log | awk '
  / (warning|error): / { keep = !seen[$0]++ }
  /^[0-9]+ (warning|error)s? generated\.$/ { next }
  keep { print }' > "$out/all"
n=$(grep -cE '^[^ ].*:[0-9]+:[0-9]+: (warning|error): ' "$out/all" || true)
if ((n)); then
  cat "$out/all"
  echo "tidy: $n findings" >&2
  exit 1
fi
# clang-tidy failed with no diagnostic to show (a crash): its whole log.
failed=("$out"/*.failed)
if [ -e "${failed[0]}" ]; then
  for f in "${failed[@]}"; do
    echo "tidy: clang-tidy failed on $(cat "$f"):" >&2
    cat "${f%.failed}.log" >&2
  done
  exit 1
fi
echo "tidy: no findings" >&2
