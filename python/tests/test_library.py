"""How the package finds libgearbench: $GEARBENCH_LIBRARY, then pkg-config's libdir
for gearbench, then ctypes.util.find_library; an ImportError naming all three when
none gives it. Each case imports the package in a fresh interpreter."""
import ctypes.util
import os
import subprocess
import sys

import pytest

import gearbench as gb

PKG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def run_import(env_changes, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "GEARBENCH_LIBRARY"}
    # no gearbench.pc anywhere, unless the case provides one
    env["PKG_CONFIG_LIBDIR"] = str(tmp_path / "no-pc")
    env["PKG_CONFIG_PATH"] = ""
    env.update(env_changes)
    code = "import sys; sys.path.insert(0, %r); import gearbench; print(gearbench.library_path)" % PKG
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=120)


def test_environment_variable_first(tmp_path):
    p = run_import({"GEARBENCH_LIBRARY": gb.library_path}, tmp_path)
    assert p.returncode == 0 and p.stdout.strip() == gb.library_path


def test_a_wrong_environment_variable_is_an_import_error(tmp_path):
    bad = str(tmp_path / "nowhere" / "libgearbench.so")
    p = run_import({"GEARBENCH_LIBRARY": bad}, tmp_path)
    assert p.returncode != 0
    assert "ImportError: gearbench: GEARBENCH_LIBRARY=%s cannot be loaded" % bad in p.stderr


def test_pkg_config_libdir(tmp_path):
    lib = tmp_path / "prefix" / "lib"
    lib.mkdir(parents=True)
    os.symlink(os.path.abspath(gb.library_path), lib / "libgearbench.so")
    pc = tmp_path / "pc"
    pc.mkdir()
    (pc / "gearbench.pc").write_text("prefix=%s\nlibdir=${prefix}/lib\nincludedir=${prefix}/include\n\n"
                                     "Name: gearbench\nDescription: test\nVersion: 0.1.0\n"
                                     "Libs: -L${libdir} -lgearbench\n" % (tmp_path / "prefix"))
    p = run_import({"PKG_CONFIG_LIBDIR": str(pc)}, tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == str(lib / "libgearbench.so")


def test_find_library(tmp_path):
    soname = ctypes.util._get_soname(gb.library_path)
    if soname is None:
        pytest.skip("%s has no soname, so find_library cannot name it (a development build)"
                    % gb.library_path)
    d = tmp_path / "ld"
    d.mkdir()
    os.symlink(os.path.abspath(gb.library_path), d / "libgearbench.so")
    os.symlink(os.path.abspath(gb.library_path), d / soname)
    p = run_import({"LD_LIBRARY_PATH": str(d)}, tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == soname


def test_nothing_found_names_every_place(tmp_path):
    if ctypes.util.find_library("gearbench"):
        pytest.skip("libgearbench is installed on this system: find_library finds it")
    p = run_import({}, tmp_path)
    assert p.returncode != 0
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: gearbench: libgearbench (the shared library) was not found")
    for place in ("GEARBENCH_LIBRARY", "pkg-config --variable=libdir gearbench",
                  "ctypes.util.find_library('gearbench')"):
        assert place in last


def test_public_names():
    assert all(hasattr(gb, n) for n in gb.__all__)
    assert gb.Error.__module__ == "gearbench" and gb.DataError.__module__ == "gearbench"
