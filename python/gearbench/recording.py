"""Recordings: named 1-D channels with their own rate, unit and ppr, and metadata
(include/gearbench/recording.h, docs/io.md). Channel data are read-only numpy views
of the library's memory (no copy), kept valid by the Recording they come from."""
import math

import numpy as np

from ._lib import ffi, lib, check, check_ptr, cstr, cstr_array, pystr, invalid, NotFoundError

FORMATS = {"auto": 0, "hdf5": 1, "sndfile": 2, "csv": 3, "mat": 4, "tdms": 5, "uff58": 6}
FORMAT_NAMES = {v: k for k, v in FORMATS.items()}


def _format(name):
    if name is None:
        return 0
    try:
        return FORMATS[name.lower()]
    except (KeyError, AttributeError):
        raise invalid("unknown format %r (one of %s)", name, ", ".join(FORMATS)) from None


def view(ptr, n, owner, writeable=False):
    """A float64 numpy array over ptr[n] (no copy) that keeps `owner` alive for as
    long as the array (or any view of it) lives."""
    if n == 0 or ptr == ffi.NULL:
        a = np.empty(0)
    else:
        keep = ffi.gc(ffi.cast("double *", ptr), lambda _p, _owner=owner: None)
        a = np.frombuffer(ffi.buffer(keep, n * 8), dtype=np.float64)
    a.flags.writeable = writeable
    return a


def owned(ptr, n):
    """A numpy array over a malloc'd double[n] handed over by the library: no copy,
    freed (free()) when the array is collected."""
    if ptr == ffi.NULL:
        return np.empty(0)
    keep = ffi.gc(ptr, _free)
    if n == 0:
        return np.empty(0)
    return np.frombuffer(ffi.buffer(keep, n * 8), dtype=np.float64)


def _free(p):
    from ._lib import libc
    libc.free(p)


def as_doubles(x, name="data"):
    """A C-contiguous float64 1-D array for x (no copy when it already is one) and the
    double* cdata pointing into it."""
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise invalid("%s must be one-dimensional (its shape is %s)", name, a.shape)
    return a, ffi.from_buffer("double[]", a)


class Channel:
    """One channel: name, unit ("" when unknown), rate (Hz), ppr (0 when not a pulse
    channel) and data, a read-only float64 view of the recording's samples. The view
    keeps the recording alive; np.array(channel.data) makes a copy you may modify."""
    __slots__ = ("name", "unit", "rate", "ppr", "data")

    def __init__(self, name, unit, rate, ppr, data):
        self.name, self.unit, self.rate, self.ppr, self.data = name, unit, rate, ppr, data

    def __len__(self):
        return len(self.data)

    def __array__(self, dtype=None):
        return self.data if dtype is None else self.data.astype(dtype)

    @property
    def time(self):
        """Sample times (s, from 0): a new array."""
        return np.arange(len(self.data)) / self.rate

    def __repr__(self):
        return "Channel(%r, unit=%r, rate=%g, ppr=%d, %d samples)" % (
            self.name, self.unit, self.rate, self.ppr, len(self.data))


class Recording:
    """A recording (gb_recording). Build one empty and add() channels, with
    Recording.from_arrays(), or read() a file. Channels are looked up by name
    (rec["acc_worm_y"]) or index; `metadata` is a dict copy of /meta."""

    def __init__(self, _handle=None):
        h = lib.gb_recording_create() if _handle is None else _handle
        self._h = ffi.gc(check_ptr(h), lib.gb_recording_destroy)

    @classmethod
    def from_arrays(cls, channels, rate, units=None, ppr=None, metadata=None):
        """channels: a dict name -> 1-D array (copied into the recording); rate: Hz for
        all, or a dict name -> Hz; units / ppr: dicts name -> unit / pulses per
        revolution; metadata: dict key -> number or str."""
        rec = cls()
        for name, data in channels.items():
            r = rate[name] if isinstance(rate, dict) else rate
            u = (units or {}).get(name, "")
            p = (ppr or {}).get(name, 0)
            rec.add(name, data, r, unit=u, ppr=p)
        for k, v in (metadata or {}).items():
            rec.set_meta(k, v)
        return rec

    def add(self, name, data, rate, unit="", ppr=0):
        """Add a channel (the samples are copied; GB_EINVAL for an empty or repeated name
        or a bad rate)."""
        a, p = as_doubles(data, "channel '%s'" % name)
        check(lib.gb_recording_add(self._h, name.encode(), (unit or "").encode(), float(rate), p, a.size))
        if ppr:
            check(lib.gb_recording_set_ppr(self._h, len(self) - 1, int(ppr)))
        return self

    def set_unit(self, name, unit):
        check(lib.gb_recording_set_unit(self._h, self._index(name), unit.encode()))

    def set_ppr(self, name, ppr):
        check(lib.gb_recording_set_ppr(self._h, self._index(name), int(ppr)))

    def set_meta(self, key, value):
        """Set a /meta entry: a number (int or float) or a str."""
        if isinstance(value, str):
            check(lib.gb_recording_set_meta_string(self._h, key.encode(), value.encode()))
        else:
            check(lib.gb_recording_set_meta_number(self._h, key.encode(), float(value)))

    @property
    def metadata(self):
        """The metadata as a new dict (numbers as float, strings as str)."""
        out = {}
        for i in range(lib.gb_recording_meta_count(self._h)):
            isnum = ffi.new("int *")
            key = lib.gb_recording_meta_key(self._h, i, isnum)
            if isnum[0]:
                v = ffi.new("double *")
                check(lib.gb_recording_get_meta_number(self._h, key, v))
                out[pystr(key)] = v[0]
            else:
                s = ffi.new("char **")
                check(lib.gb_recording_get_meta_string(self._h, key, ffi.cast("const char **", s)))
                out[pystr(key)] = pystr(s[0])
        return out

    @property
    def format(self):
        """The format it was read from ("hdf5", "csv", ...; "auto" when built in memory)."""
        return FORMAT_NAMES.get(lib.gb_recording_format(self._h), "auto")

    def __len__(self):
        return lib.gb_recording_count(self._h)

    @property
    def names(self):
        return [self[i].name for i in range(len(self))]

    def __iter__(self):
        return iter(self.names)

    def __contains__(self, name):
        return lib.gb_recording_find(self._h, name.encode()) >= 0

    def _index(self, key):
        if isinstance(key, str):
            i = lib.gb_recording_find(self._h, key.encode())
            if i < 0:
                raise NotFoundError("channel '%s' is not in the recording (it has: %s)" %
                                    (key, ", ".join(self.names)))
            return i
        i = int(key)
        if i < 0:
            i += len(self)
        return i

    def __getitem__(self, key):
        """Channel by name (NotFoundError, GB_ENOTFOUND, when absent) or index."""
        ch = ffi.new("gb_channel *")
        if isinstance(key, str):
            check(lib.gb_recording_get(self._h, key.encode(), ch))
        else:
            check(lib.gb_recording_channel(self._h, self._index(key), ch))
        return Channel(pystr(ch.name), pystr(ch.unit), ch.sample_rate, ch.ppr,
                       view(ch.data, ch.length, self))

    def channels(self):
        return [self[i] for i in range(len(self))]

    def write(self, path, format=None, float32=False, deflate_level=-1, mat_version=0, uff_binary=False):
        """Write every channel and the metadata (gb_recording_write): format None picks
        it from the file name's ending (.csv, .mat, .tdms, .uff/.unv; else HDF5)."""
        opt = ffi.new("gb_write_options *")
        opt.format = _format(format)
        opt.float32 = 1 if float32 else 0
        opt.deflate_level = deflate_level
        opt.mat_version = mat_version
        opt.uff_binary = 1 if uff_binary else 0
        check(lib.gb_recording_write(self._h, str(path).encode(), opt))

    def __repr__(self):
        return "Recording(%s)" % ", ".join("%s[%d]" % (c.name, len(c)) for c in self.channels())


def read_options(format=None, names=None, channels=None, rate=None, units=None):
    """(gb_read_options *, keep-alive) from the keyword arguments of read()."""
    opt = ffi.new("gb_read_options *")
    keep = []
    opt.format = _format(format)
    if names is not None:
        s = names if isinstance(names, str) else ",".join(names)
        c = cstr(s)
        keep.append(c)
        opt.names = c
    if channels is not None:
        if isinstance(channels, str):
            channels = [channels]
        arr, k = cstr_array(list(channels))
        keep += [arr, k]
        opt.channels = ffi.cast("const char *const *", arr)
        opt.n_channels = len(channels)
    if rate is not None:
        if not (rate > 0 and math.isfinite(rate)):
            raise invalid("rate must be a finite number > 0 Hz (got %r)", rate)
        opt.rate_hz = float(rate)
    if units is not None:
        items = ["%s=%s" % kv for kv in units.items()] if isinstance(units, dict) else list(units)
        arr, k = cstr_array(items)
        keep += [arr, k]
        opt.units = ffi.cast("const char *const *", arr)
        opt.n_units = len(items)
    return opt, keep


def read(path, format=None, names=None, channels=None, rate=None, units=None):
    """Read a recording file (gb_recording_read): HDF5, audio (WAV, FLAC, ...), CSV,
    MAT, TDMS or UFF58, detected from the content unless `format` says. names: audio
    channel names ("a,b,c" or a list); channels: load only these; rate: Hz for
    channels whose file carries none (a bare MAT vector); units: {channel: unit}
    (replaces the file's). Raises NoInputError (GB_ENOINPUT) for a missing or
    foreign file, DataError, NotFoundError, InvalidError."""
    opt, keep = read_options(format, names, channels, rate, units)
    h = lib.gb_recording_read(str(path).encode(), opt)
    del keep
    return Recording(check_ptr(h))
