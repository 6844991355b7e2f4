#!/usr/bin/env bash
# Checks that every C++ file under lib/ cmd/ tests/ bench/ is formatted as .clang-format says,
# with Debian 12's clang-format 14 (scripts/install-packages.sh installs it; another version
# formats some constructs differently). Prints the files that are not and exits 1 if any;
# `clang-format -i FILE...` formats them. Environment: CLANG_FORMAT (default clang-format).
set -euo pipefail
cd "$(dirname "$0")/.."

cf=${CLANG_FORMAT:-clang-format}
version=$("$cf" --version) || { echo "check-format: $cf not found" >&2; exit 1; }
if ! [[ $version =~ version\ 14\. ]]; then
  echo "check-format: $cf is not clang-format 14 ($version)" >&2
  exit 1
fi

mapfile -t files < <(find lib cmd tests bench -type f \( -name '*.h' -o -name '*.cpp' \) | sort)
bad=()
for f in "${files[@]}"; do
  "$cf" --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if ((${#bad[@]})); then
  echo "check-format: ${#bad[@]} of ${#files[@]} files are not formatted (clang-format -i FILE...):" >&2
  printf '%s\n' "${bad[@]}"
  exit 1
fi
echo "check-format: all ${#files[@]} files formatted" >&2
