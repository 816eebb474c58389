#!/usr/bin/python3
"""Rewrites the generated key tables of docs/scene-format.md from the key table of the build:
every block between "<!-- keys: SECTION -->" and "<!-- end keys -->" becomes the output of
`ringflow keys SECTION`. Usage: scripts/update_scene_doc.py [BINARY] (default build/ringflow).
The test Cli.SceneFormatDocShowsTheKeyTables fails while the doc is behind the code."""
import re
import subprocess
import sys

binary = sys.argv[1] if len(sys.argv) > 1 else "build/ringflow"
path = "docs/scene-format.md"
text = open(path, encoding="utf-8").read()


def table(match):
    section = match.group(1)
    out = subprocess.run([binary, "keys", section], check=True, capture_output=True, text=True).stdout
    return f"<!-- keys: {section} -->\n{out}<!-- end keys -->"


new = re.sub(r"<!-- keys: (\w+) -->\n.*?<!-- end keys -->", table, text, flags=re.S)
if new != text:
    open(path, "w", encoding="utf-8").write(new)
    print(f"{path}: key tables updated")
else:
    print(f"{path}: key tables current")
