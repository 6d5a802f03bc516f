"""The worm-gear model: its parameters (the parameter file's keys, SECTION.KEY, in
the file's units), the numerical bench that simulates a recording, and the modes
(include/gearbench/model.h, docs/model.md)."""
import os
from collections import namedtuple

import numpy as np

from ._lib import ffi, lib, check, pystr
from .recording import Recording


def default_params_path():
    """The shipped datasets/worm-gear.ini as the library finds it
    (gb_params_default_path: $GEARBENCH_PARAMS, the source tree, the install's data
    folder); NoInputError naming the candidates when none is readable."""
    buf = ffi.new("char[]", 4096)
    check(lib.gb_params_default_path(buf, 4096))
    return pystr(buf)


def _format_value(v):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return repr(v)
    return str(v)


class Params:
    """Model parameters (gb_params). Params() loads the shipped parameter file;
    Params(path) another one; Params(None, builtin=True) the built-in values (no mesh
    stiffness source). overrides: a dict {"operation.worm_speed_rpm": 1500, ...} or a
    list of "section.key=value", applied in order (gb_params_set; ConfigError naming
    the key). p["gearbox.gear_teeth"] reads a value in file units (a float when it is
    a number, else the text), p[key] = value sets one."""

    def __init__(self, path=None, overrides=None, builtin=False):
        self._p = ffi.new("gb_params *")
        lib.gb_params_init(self._p)
        if not builtin:
            check(lib.gb_params_load(self._p, os.fspath(path or default_params_path()).encode()))
        self.update(overrides)

    def update(self, overrides):
        if overrides is None:
            return self
        items = overrides.items() if isinstance(overrides, dict) else \
            (a.split("=", 1) if "=" in a else (a, "") for a in overrides)
        for k, v in items:
            self[k.strip()] = v if isinstance(v, str) else _format_value(v)
        return self

    def __setitem__(self, key, value):
        check(lib.gb_params_set(self._p, ("%s=%s" % (key, _format_value(value))).encode()))

    def text(self, key):
        """The value of `key` as the parameter file writes it ("" when absent)."""
        buf = ffi.new("char[]", 8192)
        check(lib.gb_params_format(self._p, key.encode(), buf, 8192))
        return pystr(buf)

    def __getitem__(self, key):
        s = self.text(key)
        try:
            return float(s)
        except ValueError:
            return s

    def keys(self):
        return [pystr(lib.gb_params_key_name(i)) for i in range(lib.gb_params_key_count())]

    def to_dict(self):
        return {k: self[k] for k in self.keys()}

    def validate(self):
        """ConfigError naming the first value out of its range, else None."""
        check(lib.gb_params_validate(self._p))

    def warnings(self):
        buf = ffi.new("char[]", 4096)
        n = lib.gb_params_warnings(self._p, buf, 4096)
        return pystr(buf).splitlines() if n else []

    def copy(self):
        c = Params(builtin=True)
        c._p[0] = self._p[0]
        return c


def _params(params, overrides):
    if isinstance(params, Params):
        p = params.copy() if overrides else params
        return p.update(overrides)
    return Params(params, overrides)


def _progress_callback(progress):
    """(cdata callback or NULL, holder) for a Python progress(fraction) -> cancel?"""
    if progress is None:
        return ffi.NULL, None
    state = {}

    @ffi.callback("int(double, void *)")
    def cb(fraction, user):
        try:
            return 1 if progress(fraction) else 0
        except BaseException as e:   # the exception is raised again after the call
            state["exc"] = e
            return 1
    return cb, state


def simulate(params=None, overrides=None, progress=None):
    """Simulate the model (gb_simulate): a Recording with the bearing forces
    (bearing_worm_x ... bearing_gear_z, N), theta_worm, theta_gear (rad), te (m),
    mesh_force (N), torque_worm (N m) and the pulse trains tach_worm, tach_gear (V,
    ppr attributes), and /meta. params: a Params, a parameter file path, or None
    (the shipped file); overrides as Params. progress(fraction) may return True to
    cancel (CancelledError, GB_ECANCELLED)."""
    p = _params(params, overrides)
    out = ffi.new("gb_recording **")
    cb, state = _progress_callback(progress)
    rc = lib.gb_simulate(p._p, out, cb, ffi.NULL)
    if state and "exc" in state:
        raise state["exc"]
    check(rc)
    return Recording(out[0])


Mode = namedtuple("Mode", "frequency_hz damping_ratio dof shape")
Mode.__doc__ = ("A mode: undamped natural frequency (Hz), damping ratio, dominant DOF "
                "('x_w', 'theta_w', ...) and the mass-normalised shape[8] "
                "(x_w y_w z_w theta_w x_g y_g z_g theta_g).")


def modes(params=None, overrides=None):
    """The 8 modes at the mean operating point, ascending in frequency (gb_modes)."""
    p = _params(params, overrides)
    m = ffi.new("gb_mode[8]")
    n = ffi.new("size_t *")
    check(lib.gb_modes(p._p, m, n))
    return [Mode(m[i].frequency_hz, m[i].damping_ratio, pystr(m[i].dof),
                 np.array([m[i].shape[j] for j in range(8)])) for i in range(n[0])]


Statics = namedtuple("Statics", "q mesh_force input_torque")


def statics(params=None, overrides=None):
    """The mean operating point (gb_statics): q[8] (m, rad), mesh force (N), input
    torque (N m)."""
    p = _params(params, overrides)
    q = np.empty(8)
    f = ffi.new("double *")
    t = ffi.new("double *")
    check(lib.gb_statics(p._p, ffi.from_buffer("double[]", q), f, t))
    return Statics(q, f[0], t[0])


__all__ = ["Params", "default_params_path", "simulate", "modes", "Mode", "statics", "Statics"]
