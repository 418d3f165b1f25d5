#!/usr/bin/env bash
# Parses every .torpl file of programs/ and tests/ with the tree-sitter
# grammar and fails if a valid one has an ERROR or MISSING node. Not valid:
# the syntax-error examples (programs/errors/E0*.torpl) and the hostile inputs
# whose expected codes include a syntax or encoding error (`# hostile: ...
# codes E0...`) or that say `# invalid syntax:` (tests/hostile/).
set -euo pipefail
cd "$(dirname "$0")"
TS=${TREE_SITTER:-tree-sitter}
root=../..
valid=()
while IFS= read -r f; do
  case "$(basename "$f")" in
    E0*) ;;
    *) if ! grep -aEq '^# (hostile:.*codes.* E0[0-9]{3}|invalid syntax:)' "$f"; then valid+=("$f"); fi ;;
  esac
done < <(find "$root/programs" "$root/tests" -name '*.torpl' | sort)
failed=0
for f in "${valid[@]}"; do
  out=$("$TS" parse --quiet "$f" 2>&1 || true)
  if grep -Eq 'ERROR|MISSING' <<<"$out"; then
    echo "tree-sitter: $f does not parse cleanly:"
    "$TS" parse "$f" 2>/dev/null | grep -E 'ERROR|MISSING' | head -5
    failed=1
  fi
done
echo "tree-sitter: ${#valid[@]} valid programs parsed"
exit $failed
