#!/usr/bin/env bash
# Fails if firmware sources use double, the heap, exceptions, RTTI or
# iostream. Comments are stripped first (with the C preprocessor's
# comment rules via a small sed: // to end of line and /* ... */ on a line).
# Usage: firmware_rules.sh DIR...   |   firmware_rules.sh --self-test
set -u
pattern='(^|[^A-Za-z0-9_])(double|long double|malloc|calloc|realloc|free|new|delete|throw|try|catch|typeid|dynamic_cast|std::vector|std::string|std::function|std::map|std::list|std::deque|std::shared_ptr|std::unique_ptr|iostream|printf)([^A-Za-z0-9_]|$)'

check() {
  local bad=0 f
  while IFS= read -r -d '' f; do
    # Strip // comments, one-line /* */ comments and string literals, then
    # block-comment lines (starting with * or /*).
    local hits
    hits=$(sed -E 's@//.*$@@; s@/\*.*\*/@@g; s@"([^"\\]|\\.)*"@""@g' "$f" |
           grep -nE "$pattern" | grep -vE '^[0-9]+:\s*(\*|/\*)' |
           grep -vE '=\s*delete\s*;' || true)
    if [ -n "$hits" ]; then
      printf '%s:\n%s\n' "$f" "$hits" >&2
      bad=1
    fi
  done < <(find "$@" -type f \( -name '*.hpp' -o -name '*.h' -o -name '*.cpp' -o -name '*.c' \) -print0)
  return $bad
}

if [ "${1:-}" = "--self-test" ]; then
  d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
  printf 'float f(float x) { return x; }  // a double in a comment is fine\n' > "$d/ok.cpp"
  check "$d" || { echo "self-test: clean file flagged" >&2; exit 1; }
  printf 'double f(double x) { return x; }\n' > "$d/bad.cpp"
  if check "$d" 2>/dev/null; then echo "self-test: double not caught" >&2; exit 1; fi
  printf 'struct A { A(const A&) = delete; };\n' > "$d/ok2.cpp"
  rm "$d/bad.cpp"; check "$d" || { echo "self-test: '= delete' flagged" >&2; exit 1; }
  printf 'int* p = new int;\n' > "$d/heap.cpp"
  if check "$d" 2>/dev/null; then echo "self-test: new not caught" >&2; exit 1; fi
  echo "self-test ok"
  exit 0
fi
[ $# -ge 1 ] || { echo "usage: $0 DIR..." >&2; exit 2; }
if check "$@"; then echo "firmware rules ok: $*"; else echo "firmware rules violated (see above)" >&2; exit 1; fi
