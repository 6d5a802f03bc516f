"""Declarations read back from the C headers, to check python/gearbench/_cdef.py
against them (test_cdef.py): comments stripped, GB_API dropped, whitespace
normalised, so that any change of a prototype, a struct's fields or an enum's
values in include/gearbench/*.h shows up as a difference."""
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))


def include_dir():
    """The headers to check against: $GEARBENCH_INCLUDE_DIR (the folder holding
    gearbench/), else the source tree's include/."""
    d = os.environ.get("GEARBENCH_INCLUDE_DIR")
    if d:
        return d
    return os.path.normpath(os.path.join(HERE, "..", "..", "include"))


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return re.sub(r"//[^\n]*", " ", text)


def all_headers(directory=None):
    """Every public header's text, comments stripped, concatenated."""
    d = os.path.join(directory or include_dir(), "gearbench")
    parts = []
    for name in sorted(os.listdir(d)):
        if name.endswith(".h"):
            with open(os.path.join(d, name), encoding="utf-8") as f:
                parts.append(strip_comments(f.read()))
    return "\n".join(parts)


def normalise(decl):
    """One canonical spelling of a declaration: single spaces, none around
    punctuation, no GB_API, no trailing semicolon."""
    s = decl.replace("GB_API", " ")
    s = re.sub(r"\s+", " ", s).strip().rstrip(";").strip()
    s = re.sub(r"\s*([(){}\[\],;*=])\s*", r"\1", s)
    return s


def function(text, name):
    """The prototype of function `name` in `text`, or None."""
    m = re.search(r"GB_API\s+([^;{}]*?[\s*]" + re.escape(name) + r"\s*\([^;{}]*\))\s*[^;{}]*;", text)
    if m is None:
        return None
    proto = m.group(1)
    return proto


def typedef(text, name):
    """`typedef struct|enum NAME { ... } NAME;` or `typedef struct NAME NAME;`."""
    m = re.search(r"typedef\s+(struct|enum)\s+" + re.escape(name) + r"\s*\{[^{}]*\}\s*" +
                  re.escape(name) + r"\s*;", text)
    if m is not None:
        return m.group(0)
    m = re.search(r"typedef\s+struct\s+" + re.escape(name) + r"\s+" + re.escape(name) + r"\s*;", text)
    if m is not None:
        return m.group(0)
    m = re.search(r"typedef\s+[^;{}]*\(\s*\*\s*" + re.escape(name) + r"\s*\)\s*\([^;{}]*\)\s*;", text)
    return m.group(0) if m is not None else None


def define(text, name):
    m = re.search(r"#define\s+" + re.escape(name) + r"\s+([^\n]+)", text)
    return m.group(1).strip() if m is not None else None
