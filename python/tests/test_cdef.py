"""python/gearbench/_cdef.py against include/gearbench/*.h and the library: every
declaration cffi uses is the header's, token for token, and every function is
exported, so that a header change breaks this test rather than the ABI."""
import re

import pytest

import headers
import gearbench
from gearbench import _cdef


def split_declarations(text):
    """(kind, name, text) for every declaration of a cdef."""
    text = headers.strip_comments(text)
    out = []
    for m in re.finditer(r"#define\s+(\w+)\s+([^\n]+)", text):
        out.append(("define", m.group(1), m.group(2).strip()))
    text = re.sub(r"#define[^\n]*\n", "", text)
    for decl in re.findall(r"[^;{}]*(?:\{[^{}]*\}[^;{}]*)?;", text):
        d = decl.strip()
        if not d:
            continue
        m = re.match(r"typedef\s+(?:struct|enum)\s+(\w+)", d) or re.match(r"typedef[^(]*\(\s*\*\s*(\w+)", d)
        if m:
            out.append(("type", m.group(1), d))
            continue
        m = re.search(r"(\w+)\s*\(", d)
        assert m, "cannot parse the declaration %r" % d
        out.append(("function", m.group(1), d))
    return out


DECLS = split_declarations(_cdef.GEARBENCH)
FUNCTIONS = [d for d in DECLS if d[0] == "function"]
OPAQUE_HERE = {"json_t", "gb_campaign", "gb_validation"}   # full structs in the headers,
                                                          # only pointers cross here


def test_the_cdef_is_not_empty():
    assert len(FUNCTIONS) >= 70
    assert len([d for d in DECLS if d[0] == "type"]) >= 20


@pytest.fixture(scope="module")
def header_text():
    return headers.all_headers()


@pytest.mark.parametrize("kind,name,text", DECLS, ids=[d[1] for d in DECLS])
def test_declaration_matches_header(header_text, kind, name, text):
    if kind == "define":
        assert headers.define(header_text, name) == text, "#define %s differs from the header" % name
    elif kind == "function":
        h = headers.function(header_text, name)
        assert h is not None, "%s is not declared GB_API in include/gearbench/*.h" % name
        assert headers.normalise(h) == headers.normalise(text), \
            "the prototype of %s differs:\n header: %s\n cdef:   %s" % (name, h, text)
    elif name in OPAQUE_HERE:
        assert re.search(r"\b(struct\s+%s\s*\{|typedef\s+struct\s+%s\b|typedef\s+struct\s+\w+\s+%s\s*;)"
                         % (name, name, name), header_text) or name == "json_t"
    else:
        h = headers.typedef(header_text, name)
        assert h is not None, "type %s is not in include/gearbench/*.h" % name
        assert headers.normalise(h) == headers.normalise(text), \
            "the definition of %s differs:\n header: %s\n cdef:   %s" % (name, h, text)


@pytest.mark.parametrize("name", [f[1] for f in FUNCTIONS])
def test_function_exported(name):
    getattr(gearbench.lib, name)   # dlsym: AttributeError when the library lacks it


def test_system_functions_exist():
    from gearbench._lib import libc, jansson
    libc.free
    jansson.json_dumps
    jansson.json_delete


def test_a_changed_prototype_is_caught(header_text):
    """The checker itself: a prototype edited by one type fails the comparison."""
    h = headers.function(header_text, "gb_recording_add")
    changed = h.replace("size_t n", "int n")
    assert headers.normalise(h) != headers.normalise(changed)
    assert headers.normalise("int  f( const char *a ,int b )") == headers.normalise("int f(const char * a, int b)")
