#!/usr/bin/python3
"""The README's front page points at files that exist: its figure (a PNG)
and every `docs/...`, `host_sim/...`, `tests/...`, `toolchain/...` path it
names in backticks or as an image.
usage: readme_links_test.py SOURCE_DIR"""
import os
import re
import sys

src = sys.argv[1]
text = open(os.path.join(src, "README.md")).read()
images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
paths = set(images) | set(re.findall(r"`((?:docs|host_sim|tests|toolchain)/[^`\s]+)`", text))
bad = []
if not images:
    bad.append("README.md shows no figure")
for p in sorted(paths):
    full = os.path.join(src, p)
    if not os.path.exists(full):
        bad.append(f"README.md names {p}, which does not exist")
for p in images:
    full = os.path.join(src, p)
    if os.path.exists(full) and open(full, "rb").read(8) != b"\x89PNG\r\n\x1a\n":
        bad.append(f"README.md's figure {p} is not a PNG")
for b in bad:
    print("FAIL:", b)
print(f"{len(paths)} paths named, {len(images)} figures")
sys.exit(1 if bad else 0)
