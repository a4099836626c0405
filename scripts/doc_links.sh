#!/usr/bin/env bash
# Every citation of the design docs resolves: `docs/<file>.md#<anchor>` anywhere in the tracked
# tree, and `<file>.md#<anchor>` links inside docs/, must name a file in docs/ and an anchor
# in it (an `<a id="…">` or a heading's GitHub slug). scripts/test.sh runs it after the build;
# a dangling citation fails the run with file:line and the citation.
#   scripts/doc_links.sh
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
declare -A anchors
for doc in docs/*.md; do
  name="$(basename "$doc")"
  while IFS= read -r id; do anchors["$name#$id"]=1; done < <(
    grep -o '<a id="[^"]*"' "$doc" | sed 's/<a id="//; s/"$//'
    grep -E '^#+ ' "$doc" | sed -E 's/^#+ //' | tr '[:upper:]' '[:lower:]' |
      sed -E 's/[^a-z0-9 _-]//g; s/ /-/g')
done
bad=0
check() {  # where citation
  local where="$1" cite="$2" file="${2%%#*}" anchor="${2#*#}"
  if [ ! -f "docs/$file" ]; then
    echo "$where: $cite: no docs/$file" >&2
    bad=$((bad + 1))
  elif [ -z "${anchors["$file#$anchor"]+x}" ]; then
    echo "$where: $cite: no anchor '#$anchor' in docs/$file" >&2
    bad=$((bad + 1))
  fi
}
while IFS=: read -r f line text; do
  while IFS= read -r c; do check "$f:$line" "${c#docs/}"; done < <(
    grep -oE 'docs/[A-Za-z0-9_]+\.md#[A-Za-z0-9_-]+' <<<"$text")
done < <(git ls-files | grep -v '^docs/' | xargs grep -nE 'docs/[A-Za-z0-9_]+\.md#' || true)
while IFS=: read -r f line text; do
  while IFS= read -r c; do check "$f:$line" "${c#(}"; done < <(
    grep -oE '\([A-Za-z0-9_]+\.md#[A-Za-z0-9_-]+' <<<"$text")
done < <(grep -nE '\([A-Za-z0-9_]+\.md#' docs/*.md || true)
if [ "$bad" -gt 0 ]; then
  echo "doc links: $bad dangling citation(s)" >&2
  exit 1
fi
echo "doc links: every docs/ citation resolves"
