"""The angle domain: tachs and the IAS, TSA and order spectra, the measurement chain
(gb_chain_run / gb_chain_run_file) and the transmission error from two encoders
(include/gearbench/tach.h and dsp.h; docs/tach.md, docs/angle.md)."""
import math
import os
from collections import namedtuple

import numpy as np

from ._lib import ffi, lib, check, check_ptr, cstr, cstr_array, pystr, invalid
from .recording import Recording, read as read_recording, read_options, view, owned, as_doubles

POLICIES = {"refuse": 0, "repair": 1}
SOURCES = {"pulses": 0, "edges": 1, "angle": 2}


def _tach_options(ppr, threshold=None, hysteresis=None, falling=False, linear=False,
                  repair=False, tolerance=None, tape_correction=False, tape_angles=None,
                  sinc_half_width=None, into=None):
    """Fill a gb_tach_options (defaults: gb_tach_options_init); returns (cdata, keep)."""
    o = into if into is not None else ffi.new("gb_tach_options *")
    lib.gb_tach_options_init(o, int(ppr))
    keep = []
    if threshold is not None:
        o.edges.threshold = float(threshold)
    if hysteresis is not None:
        o.edges.hysteresis = float(hysteresis)
    if falling:
        o.edges.polarity = 1
    if linear:
        o.edges.method = 1
    if sinc_half_width is not None:
        o.edges.sinc_half_width = int(sinc_half_width)
    o.policy = POLICIES["repair" if repair is True else "refuse" if repair is False else repair]
    if tolerance is not None:
        o.tolerance = float(tolerance)
    o.tape_correction = 1 if tape_correction else 0
    if tape_angles is not None:
        a, p = as_doubles(tape_angles, "tape_angles")
        if a.size != int(ppr):
            raise invalid("tape_angles has %d stripes but ppr is %d", a.size, int(ppr))
        keep += [a, p]
        o.tape_angles = p
    return o, keep


class Tach:
    """A tachometer (gb_tach): checked edge times, their shaft angles and the spline
    theta(t). Tach(pulses, rate, ppr, ...) detects the edges of a sampled pulse train;
    Tach.from_edges(times, ppr) and Tach.from_angle(angle, rate) take the other kinds.
    Options: threshold (channel units; None automatic), hysteresis (0.1), falling,
    linear (linear crossings instead of the windowed sinc), repair (insert missing /
    drop extra pulses instead of refusing them), tolerance (0.35), tape_correction,
    tape_angles (stripe angles from a calibration). Arrays it returns are read-only
    views kept valid by the tach."""

    def __init__(self, pulses=None, rate=None, ppr=None, _handle=None, _owner=None, **options):
        if _handle is not None:
            self._h = _handle if _owner is not None else ffi.gc(_handle, lib.gb_tach_destroy)
            self._owner = _owner
            return
        if rate is None or ppr is None:
            raise invalid("Tach(pulses, rate, ppr): give the sample rate (Hz) and the ppr")
        x, px = as_doubles(pulses, "pulses")
        o, keep = _tach_options(ppr, **options)
        h = lib.gb_tach_from_pulses(px, x.size, float(rate), o)
        self._h = ffi.gc(check_ptr(h), lib.gb_tach_destroy)
        self._owner = None

    @classmethod
    def from_edges(cls, times, ppr, **options):
        t, pt = as_doubles(times, "times")
        o, keep = _tach_options(ppr, **options)
        return cls(_handle=check_ptr(lib.gb_tach_from_edges(pt, t.size, o)))

    @classmethod
    def from_angle(cls, angle, rate, ppr=64, counts_per_rev=0.0):
        a, pa = as_doubles(angle, "angle")
        o, keep = _tach_options(ppr)
        return cls(_handle=check_ptr(lib.gb_tach_from_angle(pa, a.size, float(rate),
                                                            float(counts_per_rev), o)))

    @property
    def ppr(self):
        return lib.gb_tach_ppr(self._h)

    @property
    def mean_rpm(self):
        """Mean speed from the first to the last edge, rpm."""
        return lib.gb_tach_mean_rpm(self._h)

    @property
    def edge_times(self):
        return view(lib.gb_tach_edge_times(self._h), lib.gb_tach_edge_count(self._h), self)

    @property
    def edge_angles(self):
        return view(lib.gb_tach_edge_angles(self._h), lib.gb_tach_edge_count(self._h), self)

    @property
    def stripe_angles(self):
        """Stripe angles used (rad, [ppr]) or None when the tape was taken as ideal."""
        p = lib.gb_tach_stripe_angles(self._h)
        return None if p == ffi.NULL else view(p, self.ppr, self)

    @property
    def first_stripe(self):
        return lib.gb_tach_first_stripe(self._h)

    @property
    def report(self):
        """The pulse check: {'missing', 'extra', 'uneven', 'first_bad_time',
        'repairs': [(time_s, 'inserted'|'removed')]}."""
        r = lib.gb_tach_report(self._h)
        reps = [(r.repairs[i].time_s, "inserted" if r.repairs[i].kind == 0 else "removed")
                for i in range(r.n_repairs)]
        return {"missing": r.missing, "extra": r.extra, "uneven": r.uneven,
                "first_bad_time": r.first_bad_time, "repairs": reps}

    def ias(self):
        """(t_mid, rpm): the elapsed-time IAS, one value per pulse interval (arrays
        handed over by the library, no copy)."""
        t = ffi.new("double **")
        r = ffi.new("double **")
        n = ffi.new("size_t *")
        check(lib.gb_tach_ias(self._h, t, r, n))
        return owned(t[0], n[0]), owned(r[0], n[0])

    def angle_grid(self, samples_per_rev, margin_s=0.0):
        """(theta_start, revolutions, t_query): the uniform angle grid of whole
        revolutions from stripe 0 (gb_tach_angle_grid)."""
        th = ffi.new("double *")
        rev = ffi.new("size_t *")
        tq = ffi.new("double **")
        check(lib.gb_tach_angle_grid(self._h, int(samples_per_rev), float(margin_s), th, rev, tq))
        return th[0], rev[0], owned(tq[0], rev[0] * int(samples_per_rev))


IAS = namedtuple("IAS", "time rpm mean_rpm tach")
IAS.__doc__ = "Instantaneous speed: time (s, interval midpoints), rpm, the tach's mean rpm, the Tach."


def _channel_of(source, name, rate):
    """(data, rate, ppr, unit) of channel `name` of a Recording, or of a bare array."""
    if isinstance(source, Recording):
        ch = source[name]
        return ch.data, ch.rate, ch.ppr, ch.unit
    if isinstance(source, (str, os.PathLike)):
        rec = read_recording(source, channels=[name])
        ch = rec[name]
        return ch.data, ch.rate, ch.ppr, ch.unit
    if rate is None:
        raise invalid("an array source needs rate= (Hz)")
    return source, float(rate), 0, ""


def tach(source, channel="tach_worm", ppr=0, rate=None, **options):
    """A Tach from a pulse channel of a Recording (or a file path, or an array with
    rate=): ppr 0 takes the channel's ppr attribute."""
    x, fs, cppr, _ = _channel_of(source, channel, rate)
    p = ppr or cppr
    if p <= 0:
        raise invalid("channel '%s' has no ppr attribute: give ppr=", channel)
    return Tach(x, fs, p, **options)


def ias(source, channel="tach_worm", ppr=0, rate=None, **options):
    """Instantaneous angular speed of a pulse tach: IAS(time, rpm, mean_rpm, tach).
    source: a Recording, a path or an array (with rate=); options as Tach."""
    t = tach(source, channel, ppr, rate, **options)
    tm, rpm = t.ias()
    return IAS(tm, rpm, t.mean_rpm, t)


def tsa_compute(y, samples_per_rev):
    """Time synchronous average of an angle-domain signal y (whole revolutions of
    samples_per_rev samples each): tsa[S] (gb_tsa_compute)."""
    a, p = as_doubles(y, "y")
    S = int(samples_per_rev)
    if S < 1 or a.size % S != 0:
        raise invalid("y has %d samples: not a whole number of revolutions of %d", a.size, S)
    out = np.empty(S)
    check(lib.gb_tsa_compute(p, a.size // S, S, ffi.from_buffer("double[]", out)))
    return out


def order_spectrum(tsa):
    """(amplitude[S/2], phase[S/2]) of a TSA of S samples (S even): single-sided peak
    amplitudes, amplitude[0] the mean; phase in rad (gb_orders)."""
    a, p = as_doubles(tsa, "tsa")
    o = check_ptr(lib.gb_orders_create(a.size))
    try:
        amp = np.empty(a.size // 2)
        ph = np.empty(a.size // 2)
        check(lib.gb_orders_execute(o, p, ffi.from_buffer("double[]", amp), ffi.from_buffer("double[]", ph)))
    finally:
        lib.gb_orders_destroy(o)
    return amp, ph


class ChainChannel:
    """One channel through the chain: tsa[S], orders[S/2] (amplitudes, channel unit),
    index = orders[mesh_order], angle (the resampled signal, keep_angle_signals) or
    None. Arrays are read-only views kept valid by the result."""
    __slots__ = ("name", "unit", "tsa", "orders", "index", "angle")

    def __init__(self, name, unit, tsa, orders, index, angle):
        self.name, self.unit, self.tsa, self.orders, self.index, self.angle = \
            name, unit, tsa, orders, index, angle

    def __repr__(self):
        return "ChainChannel(%r, index=%g %s)" % (self.name, self.index, self.unit)


class ChainResult:
    """gb_chain_result: mean_rpm, min_rpm, max_rpm, revolutions, samples_per_rev,
    mesh_order, theta_start (rad), first_edge_s, last_edge_s, t_query (the grid's
    times, or None with drop_time_grid), tach (a Tach view) and channels, a dict
    name -> ChainChannel in the chain's order. No array is copied."""

    def __init__(self, handle):
        r = ffi.gc(handle, lib.gb_chain_result_destroy)
        self._h = r
        self.mean_rpm, self.min_rpm, self.max_rpm = r.mean_rpm, r.min_rpm, r.max_rpm
        self.revolutions, self.samples_per_rev, self.mesh_order = r.revolutions, r.samples_per_rev, r.mesh_order
        self.theta_start, self.first_edge_s, self.last_edge_s = r.theta_start, r.first_edge_s, r.last_edge_s
        S, R = r.samples_per_rev, r.revolutions
        self.t_query = None if r.t_query == ffi.NULL else view(r.t_query, R * S, self)
        self.channels = {}
        for i in range(r.n_channels):
            c = r.channels[i]
            name = pystr(c.name)
            self.channels[name] = ChainChannel(
                name, pystr(c.unit), view(c.tsa, S, self), view(c.orders, S // 2, self), c.index,
                None if c.angle == ffi.NULL else view(c.angle, R * S, self))
        self.tach = Tach(_handle=r.tach, _owner=self)

    def __getitem__(self, name):
        return self.channels[name]

    def __repr__(self):
        return "ChainResult(%d revolutions at %.2f rpm, S=%d, channels=%s)" % (
            self.revolutions, self.mean_rpm, self.samples_per_rev, list(self.channels))


def _chain_options(tach="tach_worm", samples_per_rev=1024, mesh_order=1, channels=None, ppr=0,
                   tach_source="pulses", counts_per_rev=0.0, from_s=0.0, to_s=math.inf,
                   max_speed_variation=None, keep_angle_signals=False, drop_time_grid=False,
                   jobs=0, **tach_options):
    o = ffi.new("gb_chain_options *")
    lib.gb_chain_options_init(o)
    keep = [cstr(tach)]
    o.tach = keep[0]
    _, tkeep = _tach_options(ppr, into=ffi.addressof(o, "tach_opt"), **tach_options)
    keep.append(tkeep)
    o.samples_per_rev = int(samples_per_rev)
    o.mesh_order = int(mesh_order)
    if channels is not None:
        if isinstance(channels, str):
            channels = [channels]
        arr, k = cstr_array(list(channels))
        keep += [arr, k]
        o.channels = ffi.cast("const char *const *", arr)
        o.n_channels = len(channels)
    o.keep_angle_signals = 1 if keep_angle_signals else 0
    o.drop_time_grid = 1 if drop_time_grid else 0
    o.jobs = int(jobs)
    try:
        o.tach_source = SOURCES[tach_source]
    except KeyError:
        raise invalid("tach_source must be one of %s (got %r)", ", ".join(SOURCES), tach_source) from None
    o.counts_per_rev = float(counts_per_rev)
    o.from_s, o.to_s = float(from_s), float(to_s)
    if max_speed_variation is not None:
        o.max_speed_variation = float(max_speed_variation)
    return o, keep


def chain(source, tach="tach_worm", samples_per_rev=1024, mesh_order=1, channels=None, *,
          read=None, **options):
    """The measurement chain (IAS, angle grid, anti-aliased resampling, TSA, orders,
    index) of every selected channel against the reference tach: a ChainResult.
    source: a Recording (gb_chain_run) or a path (gb_chain_run_file: reads only the
    channels it needs, a chunk at a time; `read` a dict of read() options: format,
    names, rate, units). channels: names (default all but pulse channels). Options:
    ppr (0: the channel's attribute), tach_source ("pulses", "edges", "angle"),
    counts_per_rev, from_s, to_s, max_speed_variation (0.10; math.inf for none),
    keep_angle_signals, drop_time_grid, jobs (threads for the channels, 0: one per core;
    the same result to the bit) and the Tach options."""
    o, keep = _chain_options(tach, samples_per_rev, mesh_order, channels, **options)
    if isinstance(source, Recording):
        if read:
            raise invalid("read= options apply to a path, not to a Recording")
        h = lib.gb_chain_run(source._h, o)
    else:
        ro, rkeep = read_options(**(read or {}))
        h = lib.gb_chain_run_file(os.fspath(source).encode(), ro, o)
    return ChainResult(check_ptr(h))


def tsa(source, channel, tach="tach_worm", samples_per_rev=1024, **options):
    """The TSA (samples_per_rev values over one revolution of the reference tach) of
    one channel, through chain()."""
    return chain(source, tach, samples_per_rev, channels=[channel], **options).channels[channel].tsa


def orders(source, channel, tach="tach_worm", samples_per_rev=1024, **options):
    """The order spectrum (amplitudes of orders 0 .. S/2 - 1 of the reference shaft)
    of one channel, through chain()."""
    return chain(source, tach, samples_per_rev, channels=[channel], **options).channels[channel].orders


def synthesize_pulses(theta, theta_rate, n, rate, ppr, stripe_angles=None, duty=0.5, low=0.0,
                      high=5.0, bandwidth=0.9, phase=0.0):
    """(pulses[n], rising_edge_times): the band-limited pulse train a DAQ sampling at
    `rate` records from a tape of ppr stripes on a shaft turning by theta (rad,
    sampled at theta_rate from t = 0), and the exact edge times (gb_pulse_synthesize)."""
    th, pth = as_doubles(theta, "theta")
    o = ffi.new("gb_pulse_synth_options *")
    lib.gb_pulse_synth_options_init(o, int(ppr))
    keep = []
    if stripe_angles is not None:
        sa, ps = as_doubles(stripe_angles, "stripe_angles")
        keep += [sa, ps]
        o.stripe_angles = ps
    o.duty, o.low, o.high, o.bandwidth, o.phase = duty, low, high, bandwidth, phase
    out = np.empty(int(n))
    edges = ffi.new("double **")
    ne = ffi.new("size_t *")
    check(lib.gb_pulse_synthesize(pth, th.size, float(theta_rate), ffi.from_buffer("double[]", out),
                                  out.size, float(rate), o, edges, ne))
    return out, owned(edges[0], ne[0])
