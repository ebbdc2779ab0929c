#!/usr/bin/env bash
# The documentation holds together: every relative link of README.md and docs/**/*.md names a
# file that exists, and docs/README.md (the index) links every page of docs/ (each .md file;
# a folder's pages through its README.md or results page as the index lists them).
set -u
root="$2"
python3 - "$root" <<'PY'
import glob, os, re, sys
root = sys.argv[1]
os.chdir(root)
pages = ["README.md"] + sorted(glob.glob("docs/**/*.md", recursive=True))
fail = []
for page in pages:
    text = open(page, encoding="utf-8").read()
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if target.startswith(("http://", "https://", "mailto:", "#")):
            continue
        path = os.path.normpath(os.path.join(os.path.dirname(page), target.split("#")[0]))
        if not os.path.exists(path):
            fail.append(f"{page}: the link ({target}) names no file")
index = open("docs/README.md", encoding="utf-8").read()
linked = {os.path.normpath(os.path.join("docs", t.split("#")[0]))
          for t in re.findall(r"\]\(([^)\s]+)\)", index)}
for page in pages[1:]:
    if page != "docs/README.md" and page not in linked:
        fail.append(f"docs/README.md does not link {page}")
if fail:
    print("FAIL:\n  " + "\n  ".join(fail))
    sys.exit(1)
print(f"docs: {len(pages)} pages, every relative link resolves, the index links every page of docs/")
PY
