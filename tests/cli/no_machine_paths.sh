#!/usr/bin/env bash
# No committed file names a folder of the machine it was written on: a home directory
# (/home/USER, /Users/USER, /root) or the workspace of the machines this project was developed
# on (/work). System paths (/usr/include, /tmp, /dev/null, /proc) are not machine paths.
# Every file `git ls-files` lists is read as text (binary files are passed over); skipped with a
# message outside a git checkout.
set -u
root="$2"
if ! git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "not a git checkout: committed files not scanned"; exit 0
fi
# A path starts the word it stands in (after a space, quote, bracket, '=', ':' or '`'); the
# character classes keep this file from matching itself.
pattern='(^|[][[:space:]"'"'"'`=:(,{<>])/([w]ork|[r]oot|[h]ome/[A-Za-z0-9_.-]+|[U]sers/[A-Za-z0-9_.-]+)/'
hits="$(cd "$root" && git ls-files -z | xargs -0 grep -InE "$pattern" -- 2>/dev/null)"
if [ -n "$hits" ]; then
  echo "FAIL: committed files hold machine paths (name them relative to the repository,"
  echo "the scenes folder or \$HOME):"
  printf '%s\n' "$hits" | cut -c1-200 | head -40
  exit 1
fi
echo "machine paths: none in $(cd "$root" && git ls-files | wc -l) committed files"
