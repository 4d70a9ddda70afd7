#!/usr/bin/env bash
# The project's C++ style (.clang-format; docs/DEVELOPING.md) over every C++ file git tracks,
# with Debian 12's clang-format 14 (another version formats some lines differently).
#   scripts/format.sh          reformat them in place
#   scripts/format.sh --check  change nothing; name each line that is not formatted, exit 1 if any (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=$(command -v clang-format-14 || true)
if [[ -z $fmt ]] || ! "$fmt" --version | grep -q ' 14\.'; then
  echo "format: no clang-format 14 (apt-get install clang-format-14; another version formats some lines differently)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.cc')
if [[ ${1:-} == "--check" ]]; then
  if ! "$fmt" --dry-run -Werror "${files[@]}"; then
    echo "format: the files above are not formatted: scripts/format.sh formats them" >&2
    exit 1
  fi
  echo "format: ${#files[@]} files formatted"
else
  "$fmt" -i "${files[@]}"
fi
