"""The transmission error from the worm and gear encoders (paper Eq. 22,
docs/tach.md), as `gearbench te` computes it: both tachs (tape geometry from
calibration recordings when given), the speed-ratio check, the worm's angle grid
within both tachs' edges, gb_te_compute on it, its TSA over the whole worm
revolutions, the order spectrum and the index at the mesh order Z_w.

The tachs are built here (gb_tach_from_pulses, the stripe angles of a calibration
recording); everything after is gb_te_run (include/gearbench/chain.h), the one TE
pipeline the CLI and the validation use, so Python gives their numbers."""
import math
import os

import numpy as np

from ._lib import ffi, lib, check_ptr, cstr, invalid, pystr, Error
from .recording import Recording, read as read_recording, view
from .analysis import Tach
from .model import Params, default_params_path

SIGN_CONVENTION = ("positive when the worm leads the gear: the model's mesh compression "
                   "delta (docs/model.md)")


class TEResult:
    """te_tsa[S] (m), orders[S/2] (m), index (orders[mesh_order]), te (the TE on the
    whole grid, m), t_query (its times, s), revolutions, samples_per_rev,
    mesh_order (Z_w), theta_start (rad), mean_rpm (worm, over the grid), gear_mean_rpm,
    speed_ratio (worm/gear measured), lead_angle_deg, first_edge_s, last_edge_s,
    worm_tape / gear_tape ("uncorrected", "calibrated", "corrected"),
    missing_pulses, extra_pulses, warnings (a list: an uncorrected tape whose own
    stripe errors are a noticeable part of the TE), sign_convention, worm and gear
    (the Tach objects). The arrays are read-only views of gb_te_run's result (no
    copy)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def __repr__(self):
        return "TEResult(%d revolutions at %.2f rpm, index %.4g m at order %d)" % (
            self.revolutions, self.mean_rpm, self.index, self.mesh_order)


def _geometry(params, overrides, pressure_angle_deg, lead_angle_deg, worm_radius_mm,
              gear_radius_mm, worm_starts, gear_teeth):
    if isinstance(params, Params):
        p = params.copy().update(overrides)
    elif params is not None:
        p = Params(params, overrides)
    else:
        try:
            path = default_params_path()
        except Error:
            path = None
        p = Params(path, overrides, builtin=path is None)
    g = ffi.new("gb_te_geometry *")
    raw = p._p
    g.pressure_angle_rad = raw.pressure_angle_rad if pressure_angle_deg is None else \
        math.radians(pressure_angle_deg)
    g.lead_angle_rad = math.nan if lead_angle_deg is None else math.radians(lead_angle_deg)
    g.worm_radius_m = raw.worm_radius_m if worm_radius_mm is None else worm_radius_mm * 1e-3
    g.gear_radius_m = raw.gear_radius_m if gear_radius_mm is None else gear_radius_mm * 1e-3
    g.worm_starts = raw.worm_starts if worm_starts is None else int(worm_starts)
    g.gear_teeth = raw.gear_teeth if gear_teeth is None else int(gear_teeth)
    return g


def _prefixed(e, prefix):
    """The same exception class with `prefix` before the library's message."""
    return type(e)(prefix + e.message) if type(e) is not Error else Error(prefix + e.message, e.code)


def _calibrate(cal, name, ppr, opts, read_opts):
    rec = cal if isinstance(cal, Recording) else read_recording(cal, channels=[name], **read_opts)
    ch = rec[name]
    p = ppr or ch.ppr
    if p <= 0:
        raise invalid("calibration channel '%s' has no ppr attribute: give its ppr", name)
    o = dict(opts)
    o.pop("tape_angles", None)
    o["tape_correction"] = True
    try:
        t = Tach(ch.data, ch.rate, p, **o)
    except Error as e:
        raise _prefixed(e, "calibration '%s', channel '%s': " % (cal if isinstance(cal, (str, os.PathLike))
                                                                  else "<Recording>", name)) from None
    return np.array(t.stripe_angles)


def te(source, worm_tach="tach_worm", gear_tach="tach_gear", worm_ppr=0, gear_ppr=0, *,
       params=None, overrides=None, samples_per_rev=1024, from_s=0.0, to_s=math.inf,
       tape_calibration=None, gear_tape_calibration=None, worm_tape_correction=False,
       gear_tape_correction=False, pressure_angle_deg=None, lead_angle_deg=None,
       worm_radius_mm=None, gear_radius_mm=None, worm_starts=None, gear_teeth=None,
       worm_options=None, gear_options=None, read=None, max_ratio_error=0.01, tape_check=True,
       **tach_options):
    """The transmission error of a recording (a Recording or a path) from two pulse
    tachs: a TEResult. The gearbox geometry comes from params (a Params or a
    parameter file; default the shipped one) with overrides, or the single-value
    arguments; tape_calibration / gear_tape_calibration: a calibration recording
    (Recording or path) whose tach of the same name gives that tape's geometry.
    tach_options (threshold, hysteresis, falling, linear, repair, tolerance) apply
    to both tachs, worm_options / gear_options (dicts) to one. Raises DataError when
    the measured speed ratio is off Z_g/Z_w by more than max_ratio_error (1 %), as
    `gearbench te`. tape_check: warn about an uncorrected tape's own stripe errors."""
    S = int(samples_per_rev)
    if worm_tach == gear_tach:
        raise invalid("the worm and gear tachs are the same channel '%s'", worm_tach)
    if worm_tape_correction and tape_calibration is not None:
        raise invalid("worm_tape_correction and tape_calibration exclude each other")
    if gear_tape_correction and gear_tape_calibration is not None:
        raise invalid("gear_tape_correction and gear_tape_calibration exclude each other")
    g = _geometry(params, overrides, pressure_angle_deg, lead_angle_deg, worm_radius_mm,
                  gear_radius_mm, worm_starts, gear_teeth)
    read_opts = dict(read or {})
    rec = source if isinstance(source, Recording) else \
        read_recording(source, channels=[worm_tach, gear_tach], **read_opts)
    cw, cg = rec[worm_tach], rec[gear_tach]
    wppr, gppr = worm_ppr or cw.ppr, gear_ppr or cg.ppr
    if wppr <= 0:
        raise invalid("channel '%s' has no ppr attribute: give worm_ppr", worm_tach)
    if gppr <= 0:
        raise invalid("channel '%s' has no ppr attribute: give gear_ppr", gear_tach)
    wopt = dict(tach_options, **(worm_options or {}))
    gopt = dict(tach_options, **(gear_options or {}))
    wcal = _calibrate(tape_calibration, worm_tach, wppr, wopt, read_opts) \
        if tape_calibration is not None else None
    gcal = _calibrate(gear_tape_calibration, gear_tach, gppr, gopt, read_opts) \
        if gear_tape_calibration is not None else None
    try:
        worm = Tach(cw.data, cw.rate, wppr, tape_angles=wcal, tape_correction=worm_tape_correction, **wopt)
    except Error as e:
        raise _prefixed(e, "worm tach: ") from None
    try:
        gear = Tach(cg.data, cg.rate, gppr, tape_angles=gcal, tape_correction=gear_tape_correction, **gopt)
    except Error as e:
        raise _prefixed(e, "gear tach: ") from None
    wtape = "calibrated" if wcal is not None else "corrected" if worm_tape_correction else "uncorrected"
    gtape = "calibrated" if gcal is not None else "corrected" if gear_tape_correction else "uncorrected"
    return _te_run(worm, gear, g, S, from_s, to_s, max_ratio_error, worm_tach, gear_tach,
                   wtape, gtape, tape_check)


TAPES = {"uncorrected": 0, "calibrated": 1, "corrected": 2}


def _te_run(worm, gear, g, S, from_s, to_s, max_ratio_error, wname, gname, wtape, gtape, tape_check):
    """The TE through gb_te_run on two built tachs."""
    o = ffi.new("gb_te_options *")
    lib.gb_te_options_init(o)
    o.geom = g[0]
    o.samples_per_rev = S
    o.from_s, o.to_s = float(from_s), float(to_s)
    o.max_ratio_error = float(max_ratio_error)
    names = [cstr(wname), cstr(gname)]
    o.worm_name, o.gear_name = names
    o.worm_tape, o.gear_tape = TAPES[wtape], TAPES[gtape]
    o.worm_tape_check = o.gear_tape_check = 1 if tape_check else 0
    r = ffi.gc(check_ptr(lib.gb_te_run(worm._h, gear._h, o)), lib.gb_te_result_destroy)
    res = TEResult(_h=r)
    R = r.revolutions
    res.__dict__.update(
        te_tsa=view(r.tsa, S, res), orders=view(r.orders, S // 2, res), index=r.index,
        te=view(r.te, R * S, res), t_query=view(r.t_query, R * S, res), revolutions=R,
        samples_per_rev=r.samples_per_rev, mesh_order=r.mesh_order, theta_start=r.theta_start,
        mean_rpm=r.mean_rpm, gear_mean_rpm=r.gear_mean_rpm, speed_ratio=r.speed_ratio,
        lead_angle_deg=math.degrees(r.lead_angle_rad), first_edge_s=r.first_edge_s,
        last_edge_s=r.last_edge_s, worm_tape=pystr(lib.gb_te_tape_name(r.worm_tape)),
        gear_tape=pystr(lib.gb_te_tape_name(r.gear_tape)), missing_pulses=r.missing,
        extra_pulses=r.extra, sign_convention=SIGN_CONVENTION,
        warnings=[pystr(r.warnings[i]) for i in range(r.n_warnings)], worm=worm, gear=gear)
    return res
