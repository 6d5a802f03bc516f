"""Shared fixtures: the package from this source tree, the C CLI (for answers to
compare against), the repository root."""
import os
import shutil
import subprocess
import sys
import json

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, HERE)


def _cli_path():
    cands = [os.environ.get("GEARBENCH"), os.path.join(ROOT, "build", "gearbench"), shutil.which("gearbench")]
    for c in cands:
        if c and os.access(c, os.X_OK):
            return c
    return None


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Run the C CLI: cli(args..., json=True) -> parsed stdout; raises on failure."""
    path = _cli_path()
    if path is None:
        pytest.fail("the gearbench CLI was not found ($GEARBENCH, build/gearbench, PATH): the tests "
                    "compare the package against it")

    def run(*args, as_json=False, expect=0):
        p = subprocess.run([path] + [str(a) for a in args], capture_output=True, text=True, timeout=300)
        assert p.returncode == expect, "gearbench %s: exit %d\n%s" % (" ".join(map(str, args)),
                                                                      p.returncode, p.stderr)
        return json.loads(p.stdout) if as_json else p
    run.path = path
    return run
