"""Finding and loading libgearbench (cffi, ABI mode), and the library's errors as
Python exceptions. docs/python.md describes the lookup order and the exceptions."""
import ctypes.util
import glob
import math
import os
import subprocess

import cffi

from . import _cdef

ffi = cffi.FFI()
ffi.cdef(_cdef.GEARBENCH)
ffi.cdef(_cdef.SYSTEM)


def _pkg_config_libdir():
    try:
        out = subprocess.run(["pkg-config", "--variable=libdir", "gearbench"], capture_output=True,
                             text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    d = out.stdout.strip()
    return d if out.returncode == 0 and d else None


def _load():
    """The library, looked up in the documented order: $GEARBENCH_LIBRARY (a path to
    the .so), pkg-config's libdir for gearbench, ctypes.util.find_library."""
    tried = []
    path = os.environ.get("GEARBENCH_LIBRARY")
    if path:
        try:
            return ffi.dlopen(path), path
        except OSError as e:
            raise ImportError("gearbench: GEARBENCH_LIBRARY=%s cannot be loaded: %s" % (path, e)) from e
    tried.append("GEARBENCH_LIBRARY (not set)")
    libdir = _pkg_config_libdir()
    if libdir:
        cands = [os.path.join(libdir, "libgearbench.so")] + \
            sorted(glob.glob(os.path.join(libdir, "libgearbench.so.*")), reverse=True)
        for c in cands:
            if os.path.exists(c):
                try:
                    return ffi.dlopen(c), c
                except OSError as e:
                    tried.append("pkg-config libdir %s: %s" % (c, e))
                    break
        else:
            tried.append("pkg-config libdir %s (no libgearbench.so there)" % libdir)
    else:
        tried.append("pkg-config --variable=libdir gearbench (no gearbench.pc found)")
    name = ctypes.util.find_library("gearbench")
    if name:
        try:
            return ffi.dlopen(name), name
        except OSError as e:
            tried.append("ctypes.util.find_library('gearbench') = %s: %s" % (name, e))
    else:
        tried.append("ctypes.util.find_library('gearbench') (not found)")
    raise ImportError("gearbench: libgearbench (the shared library) was not found; tried "
                      + "; ".join(tried) + ". Set GEARBENCH_LIBRARY to the path of libgearbench.so, "
                      "or install the library (make install) so that pkg-config finds gearbench.pc")


lib, library_path = _load()


def has(name):
    """Does the loaded library export `name`?"""
    try:
        getattr(lib, name)
        return True
    except AttributeError:
        return False

libc = ffi.dlopen(None)
try:
    jansson = ffi.dlopen("libjansson.so.4")
except OSError:   # pragma: no cover - libgearbench links it, so it is there
    jansson = None


# ---- errors ---------------------------------------------------------------------------
CODES = {
    "GB_OK": 0, "GB_ENOMEM": -1, "GB_EINVAL": -2, "GB_EDATA": -3, "GB_ENOINPUT": -4,
    "GB_ECANTCREAT": -5, "GB_EIO": -6, "GB_ECONFIG": -7, "GB_ENOTFOUND": -8, "GB_ESOLVER": -9,
    "GB_EUNSTABLE": -10, "GB_ECHECK": -11, "GB_ENOTIMPL": -12, "GB_EBUSY": -13,
    "GB_ECANCELLED": -14,
}
CODE_NAMES = {v: k for k, v in CODES.items()}
globals().update(CODES)


class Error(Exception):
    """A library call failed: `message` is gb_error_message() as the library recorded
    it, `code` the gb_status (negative, e.g. GB_EDATA = -3), `name` its enum name and
    `exit_code` the CLI's exit status for it (gb_exit_code)."""
    code = None

    def __init__(self, message, code=None):
        super().__init__(message)
        self.message = message
        if code is not None:
            self.code = code

    @property
    def name(self):
        return CODE_NAMES.get(self.code, "GB_E?")

    @property
    def exit_code(self):
        return lib.gb_exit_code(self.code)

    def __str__(self):
        return self.message

    def __repr__(self):
        return "%s(%r, code=%s)" % (type(self).__name__, self.message, self.name)

    def __reduce__(self):
        return (_rebuild, (self.message, self.code))


def _rebuild(message, code):
    cls = ERRORS.get(code, Error)
    return cls(message) if cls is not Error else Error(message, code)


Error.__module__ = "gearbench"


def _error_class(cls_name, code, doc, bases=()):
    return type(cls_name, (Error,) + bases, {"code": code, "__doc__": doc, "__module__": "gearbench"})


NoMemoryError = _error_class("NoMemoryError", -1, "GB_ENOMEM: allocation failed", (MemoryError,))
InvalidError = _error_class("InvalidError", -2, "GB_EINVAL: a bad argument or option value",
                            (ValueError,))
DataError = _error_class("DataError", -3, "GB_EDATA: input data malformed or unusable")
NoInputError = _error_class("NoInputError", -4, "GB_ENOINPUT: an input cannot be opened or "
                            "is not a known format")
CantCreateError = _error_class("CantCreateError", -5, "GB_ECANTCREAT: an output cannot be created")
IOFailureError = _error_class("IOFailureError", -6, "GB_EIO: a read or write failed part way")
ConfigError = _error_class("ConfigError", -7, "GB_ECONFIG: a parameter or campaign file or an "
                           "override is wrong")
NotFoundError = _error_class("NotFoundError", -8, "GB_ENOTFOUND: a named channel, key or test "
                             "does not exist", (LookupError,))
SolverError = _error_class("SolverError", -9, "GB_ESOLVER: the integrator or an eigen-solver failed")
UnstableError = _error_class("UnstableError", -10, "GB_EUNSTABLE: the fixed step is unstable")
CheckError = _error_class("CheckError", -11, "GB_ECHECK: a validation ran and failed a tolerance")
NotImplementedFeatureError = _error_class("NotImplementedFeatureError", -12,
                                          "GB_ENOTIMPL: the feature is not built")
BusyError = _error_class("BusyError", -13, "GB_EBUSY: another writer holds the output's lock")
CancelledError = _error_class("CancelledError", -14, "GB_ECANCELLED: a callback asked to stop")

ERRORS = {c.code: c for c in (NoMemoryError, InvalidError, DataError, NoInputError, CantCreateError,
                              IOFailureError, ConfigError, NotFoundError, SolverError, UnstableError,
                              CheckError, NotImplementedFeatureError, BusyError, CancelledError)}


def error(code=None):
    """The exception for the library's last error on this thread (or for `code`)."""
    if code is None:
        code = lib.gb_error_code()
    msg = ffi.string(lib.gb_error_message()).decode("utf-8", "replace")
    if not msg:
        msg = ffi.string(lib.gb_strerror(code)).decode("utf-8", "replace")
    cls = ERRORS.get(code, Error)
    return cls(msg, code) if cls is Error else cls(msg)


def check(rc):
    """Raise the library's error for a non-zero gb_status."""
    if rc != 0:
        raise error(rc)
    return rc


def check_ptr(p):
    """Raise the library's error for a NULL from a constructor."""
    if p == ffi.NULL:
        code = lib.gb_error_code()
        raise error(code if code != 0 else -1)
    return p


def invalid(fmt, *args):
    """A Python-side argument error, as the library reports one (GB_EINVAL)."""
    return InvalidError(fmt % args if args else fmt)


# ---- small helpers -------------------------------------------------------------------
def cstr(s):
    return ffi.NULL if s is None else ffi.new("char[]", s.encode("utf-8"))


def pystr(p):
    return None if p == ffi.NULL else ffi.string(p).decode("utf-8", "replace")


def cstr_array(items):
    """(char*[] cdata, keep-alive list) for a list of str; (NULL, []) for None."""
    if items is None:
        return ffi.NULL, []
    keep = [ffi.new("char[]", s.encode("utf-8")) for s in items]
    return ffi.new("char *[]", keep), keep


def nan_if_none(x):
    return math.nan if x is None else float(x)
