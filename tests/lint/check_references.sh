#!/usr/bin/env bash
# The repository stands alone: committed code, comments and docs cite only what is in it (the paper by
# title and equation number, files by path). Fails, listing every hit, if a tracked file refers to a
# numbered issue, to reading notes or platform notes that are not committed, to a folder outside the
# repository, or to tools that are not part of it.
# Usage: check_references.sh SOURCE_DIR
# (Each pattern is spelled so that this file does not match it.)
set -euo pipefail
src=${1:?usage: check_references.sh SOURCE_DIR}
pattern='[I]ssues? #?[0-9]|[i]ssues? #?[0-9]|\bN[O]TES\b|PLATF[O]RM\.md|\.\./share[d]|/wor[k]/(shared|wt|main)|farm-[b]ench|farm-[s]tudio|duplicate[s] --(change|base)'
if git -C "$src" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  hits=$(git -C "$src" grep -nIE "$pattern" || true)     # tracked files only
else                                                      # an exported tree (no .git): every file but builds
  hits=$(cd "$src" && grep -rnIE "$pattern" --exclude-dir='build*' --exclude-dir=out --exclude-dir=.git . || true)
fi
if [[ -n $hits ]]; then
  echo "$hits"
  echo "check_references: $(wc -l <<<"$hits") reference(s) to things that are not in the repository (above):" \
       "state the reason itself, or cite the paper by title and equation, or a committed file by path" >&2
  exit 1
fi
echo "check_references: ok"
