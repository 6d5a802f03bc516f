"""The README's Python example runs as printed (from the repository root)."""
import os
import re
import subprocess
import sys

import pytest

import gearbench as gb


def readme_example(root):
    with open(os.path.join(root, "README.md"), encoding="utf-8") as f:
        text = f.read()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the README's Python section has one example"
    return blocks[0]


def test_readme_example_runs(root):
    code = readme_example(root)
    env = dict(os.environ, PYTHONPATH=os.path.join(root, "python"))
    p = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                       env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) == 4
    assert lines[0].startswith("1200.0 rpm, index ")
    assert re.fullmatch(r"TE index \S+ m over \d+ worm revolutions", lines[1])
    assert lines[3] == "-4 cannot open 'missing.h5': No such file or directory"


def test_docs_example_runs(root):
    with open(os.path.join(root, "docs", "python.md"), encoding="utf-8") as f:
        code = re.findall(r"```python\n(.*?)```", f.read(), flags=re.S)[0]
    env = dict(os.environ, PYTHONPATH=os.path.join(root, "python"))
    p = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                       env=env, timeout=300)
    assert p.returncode == 0, p.stderr
