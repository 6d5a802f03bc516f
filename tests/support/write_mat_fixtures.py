#!/usr/bin/python3
"""MAT files written by writers independent of gearbench, from a gearbench-recording
HDF5 file (read with h5py): scipy.io.savemat for MAT v5 and h5py for MAT v7.3 in
MATLAB's own layout (a 512-byte user block holding the 128-byte MAT header, one
dataset per variable with its MATLAB_class attribute, dimensions reversed, char data as
uint16). Used by tests/test_recording_mat.c and tests/cli/test_mat.sh; see docs/io.md,
"MAT files", for the layouts.

usage: write_mat_fixtures.py ORIGINAL.h5 OUTDIR
writes into OUTDIR:
  sp_plain_z.mat   v5 compressed: each channel a row vector, `fs`, NAME_ppr, NAME_unit
  sp_plain.mat     v5 uncompressed: column vectors, `dt` instead of fs
  sp_struct_z.mat  v5 compressed: a struct per channel {data, fs, unit, ppr}
  sp_struct.mat    v5 uncompressed: a struct per channel {values, dt, units}
  sp_int16.mat     v5: the accelerometer (channel acc, else the first without a ppr)
                   as int16 counts round(x * 1000) named acc, `Fs`
  sp_matrix.mat    v5: an N x 2 matrix `data` of acc and acc again negated, time vector t,
                   a sparse matrix and a struct holding a cell (neither a channel)
  sp_norate.mat    v5: a vector and nothing that gives a rate
  sp_novector.mat  v5: a string, a cell and a complex vector only
  h5_v73.mat       v7.3 (h5py): column vectors, `fs`, NAME_ppr, NAME_unit, chunked, gzip
  h5_struct_v73.mat v7.3 (h5py): a struct (group) per channel {data, fs, unit, ppr}
Every channel of ORIGINAL must have the same rate (one `fs`).
"""
import struct
import sys
import time

import h5py
import numpy as np
import scipy.io as sio
import scipy.sparse


def read_original(path):
    chans = []
    with h5py.File(path, "r") as f:
        g = f["channels"]
        for name in g:   # h5py lists by name; the tests compare by name
            d = g[name]
            unit = d.attrs.get("unit", "")
            if isinstance(unit, bytes):
                unit = unit.decode()
            chans.append({"name": name, "data": d[()].astype(np.float64),
                          "fs": float(d.attrs["sample_rate"]), "unit": str(unit),
                          "ppr": int(d.attrs.get("ppr", 0))})
    rates = {c["fs"] for c in chans}
    if len(rates) != 1:
        raise SystemExit("every channel must have one rate")
    return chans, rates.pop()


def v73_header():
    text = ("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: %s HDF5 schema 1.00 ."
            % time.strftime("%a %b %d %H:%M:%S %Y", time.gmtime(0)))
    h = text.encode("ascii").ljust(116, b" ")
    h += b"\0" * 8                      # subsystem data offset
    h += (0x0200).to_bytes(2, "little") + b"IM"
    assert len(h) == 128
    return h


def matlab_attr(obj, name, text):
    """A fixed-length NUL-terminated ASCII string, as MATLAB writes MATLAB_class (h5py's
    default for bytes is NUL-padded, which libmatio 1.5.23 reads one character short)."""
    tid = h5py.h5t.C_S1.copy()
    tid.set_size(len(text))
    tid.set_strpad(h5py.h5t.STR_NULLTERM)
    aid = h5py.h5a.create(obj.id, name.encode("ascii"), tid, h5py.h5s.create(h5py.h5s.SCALAR))
    aid.write(np.array(text.encode("ascii"), dtype="S%d" % len(text)), mtype=tid)   # bytes as they are


def h5_numeric(f, name, x):
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 0:
        x = x.reshape(1, 1)
    if x.ndim == 1:
        x = x.reshape(-1, 1)           # MATLAB N x 1
    data = x.T                          # HDF5 holds MATLAB's dims reversed
    if data.size > 16:
        d = f.create_dataset(name, data=data, chunks=(1, min(data.shape[1], 8192)),
                             compression="gzip", compression_opts=3)
    else:
        d = f.create_dataset(name, data=data)
    matlab_attr(d, "MATLAB_class", "double")


def h5_char(f, name, s):
    data = np.array([[ord(c)] for c in s], dtype=np.uint16)   # 1 x L in MATLAB
    d = f.create_dataset(name, data=data)
    matlab_attr(d, "MATLAB_class", "char")
    d.attrs["MATLAB_int_decode"] = np.int32(2)


# ---- a MATLAB timetable, in the layout MATLAB saves objects (the subsystem) ----------
# Written from the MAT v5 element format: the variable is an opaque MCOS reference, its
# properties live in the file's subsystem (a uint8 variable whose bytes are a MAT v5
# stream: a struct with field MCOS, an opaque FileWrapper__ whose content is a cell array
# of the objects' property values); the timetable's are a struct with varNames, data,
# varUnits and rowTimes, its row times (a duration's milliseconds) the double vector of
# the table's length just before it (docs/io.md).
def _el(typ, data):
    if 0 < len(data) <= 4 and typ not in (14, 15):   # MATLAB's small element
        return struct.pack("<I", len(data) << 16 | typ) + data.ljust(4, b"\0")
    pad = (-len(data)) % 8
    return struct.pack("<II", typ, len(data)) + data + b"\0" * pad


def _mat(cls, dims, name, payload, flags=0):
    body = _el(6, struct.pack("<II", cls | flags, 0))
    if cls != 17:
        body += _el(5, struct.pack("<%di" % len(dims), *dims))
    body += _el(1, name.encode())
    return _el(14, body + payload)


def _double(a):
    a = np.asarray(a, dtype=np.float64).reshape(-1, 1)
    return _mat(6, a.shape, "", _el(9, a.tobytes(order="F")))


def _char(text):
    return _mat(4, (1, len(text)) if text else (0, 0), "", _el(17, text.encode("utf-16-le")))


def _cell(items, shape=None):
    return _mat(1, shape or (len(items), 1), "", b"".join(items))


def _struct(fields):
    fl = max(len(k) for k in fields) + 1
    names = b"".join(k.encode().ljust(fl, b"\0") for k in fields)
    payload = _el(5, struct.pack("<i", fl)) + _el(1, names) + b"".join(fields.values())
    return _mat(2, (1, 1), "", payload)


def write_timetable(path, names, units, data, ms):
    rows = len(ms)
    props = _struct({"data": _cell([_double(d) for d in data], (1, len(data))),
                     "varNames": _cell([_char(n) for n in names], (1, len(names))),
                     "varUnits": _cell([_char(u) for u in units], (1, len(units))),
                     "numRows": _double([float(rows)]),
                     "rowTimes": _mat(13, (6, 1), "", _el(6, struct.pack("<6I", 0xdd000000, 2, 1, 1, 2, 2)))})
    cells = [_mat(9, (16, 1), "", _el(2, bytes(16))), _mat(6, (1, 0), "", _el(9, b"")), _double(ms), props]
    wrapper = _mat(17, (), "", _el(1, b"MCOS") + _el(1, b"FileWrapper__") + _cell(cells))
    stream = b"\x00\x01IM" + b"\0" * 4 + _struct({"MCOS": wrapper})
    ref = _mat(13, (6, 1), "", _el(6, struct.pack("<6I", 0xdd000000, 2, 1, 1, 1, 1)))
    var = _mat(17, (), "tt", _el(1, b"MCOS") + _el(1, b"timetable") + ref)
    ws = _mat(9, (len(stream), 1), "", _el(2, stream))
    head = b"MATLAB 5.0 MAT-file, written by tests/support/write_mat_fixtures.py".ljust(116, b" ")
    sub_at = 128 + len(var)
    with open(path, "wb") as fp:
        fp.write(head + struct.pack("<Q", sub_at) + struct.pack("<H", 0x0100) + b"IM" + var + ws)


def main():
    orig, out = sys.argv[1], sys.argv[2].rstrip("/")
    chans, fs = read_original(orig)
    by = {c["name"]: c for c in chans}

    d = {"fs": fs}
    for c in chans:
        d[c["name"]] = c["data"]                       # 1-D: savemat writes 1 x N
        if c["ppr"]:
            d[c["name"] + "_ppr"] = float(c["ppr"])
        if c["unit"]:
            d[c["name"] + "_unit"] = c["unit"]
    sio.savemat(out + "/sp_plain_z.mat", d, do_compression=True)

    d = {"dt": 1.0 / fs}
    for c in chans:
        d[c["name"]] = c["data"].reshape(-1, 1)        # N x 1
        if c["ppr"]:
            d[c["name"] + "_ppr"] = np.int32(c["ppr"])
        if c["unit"]:
            d[c["name"] + "_unit"] = c["unit"]
    sio.savemat(out + "/sp_plain.mat", d, do_compression=False)

    d = {}
    for c in chans:
        s = {"data": c["data"], "fs": fs, "unit": c["unit"]}
        if c["ppr"]:
            s["ppr"] = float(c["ppr"])
        d[c["name"]] = s
    sio.savemat(out + "/sp_struct_z.mat", d, do_compression=True)

    d = {}
    for c in chans:
        s = {"values": c["data"].reshape(-1, 1), "dt": 1.0 / fs, "units": c["unit"]}
        if c["ppr"]:
            s["ppr"] = np.uint16(c["ppr"])
        d[c["name"]] = s
    sio.savemat(out + "/sp_struct.mat", d, do_compression=False)

    # the accelerometer: `acc`, else the first channel without a ppr
    acc = (by["acc"] if "acc" in by else next(c for c in chans if not c["ppr"]))["data"]
    sio.savemat(out + "/sp_int16.mat", {"acc": np.round(acc * 1000.0).astype(np.int16), "Fs": fs})

    n = len(acc)
    # with a 100000 x 100000 sparse identity (stored small: not refused, not a channel)
    # and a struct holding a cell, to be walked and left alone
    sio.savemat(out + "/sp_matrix.mat", {"data": np.stack([acc, -acc], axis=1),
                                         "t": np.arange(n) / fs,
                                         "mask": scipy.sparse.identity(100000, format="csc"),
                                         "notes": {"c": np.array([["x", np.arange(2.0)]], dtype=object)}},
                do_compression=True)
    sio.savemat(out + "/sp_norate.mat", {"acc": acc})
    # a timetable of the tachs and acc, row times every 1 / fs (as ms), and one with
    # row times that are not uniform
    names = [c["name"] for c in chans]
    ms = np.arange(n) * (1000.0 / fs)
    write_timetable(out + "/tt.mat", names, [c["unit"] for c in chans], [c["data"] for c in chans], ms)
    jitter = ms + np.where(np.arange(n) % 7 == 3, 0.3 * 1000.0 / fs, 0.0)
    write_timetable(out + "/tt_jitter.mat", names, ["" for c in chans], [c["data"] for c in chans], jitter)
    # the rate only in a vendor's header struct (penway/Gear0's layout: Head_1 with
    # SampFreq and XInc beside a bare Data1), agreeing, disagreeing, or two such structs
    head = {"SampFreq": fs, "XInc": 1.0 / fs, "Points": float(n), "Name": "ch16"}
    sio.savemat(out + "/sp_head.mat", {"Data1": acc, "Head_1": head, "Count": 1.0})
    sio.savemat(out + "/sp_head_bad.mat", {"Data1": acc, "Head_1": dict(head, XInc=1.0 / (1.01 * fs))})
    sio.savemat(out + "/sp_head_two.mat", {"Data1": acc, "Head_1": head, "Head_2": {"fs": 2.0 * fs}})
    sio.savemat(out + "/sp_head_top.mat", {"Data1": acc, "Head_1": {"SampFreq": 2.0 * fs}, "fs": fs})
    cell = np.empty((1, 2), dtype=object)
    cell[0, 0] = "a"
    cell[0, 1] = np.arange(3.0)
    sio.savemat(out + "/sp_novector.mat", {"title": "no channels here", "c": cell,
                                           "z": acc[:10] + 1j * acc[:10]})

    path = out + "/h5_v73.mat"
    with h5py.File(path, "w", userblock_size=512) as f:
        h5_numeric(f, "fs", fs)
        for c in chans:
            h5_numeric(f, c["name"], c["data"])
            if c["ppr"]:
                h5_numeric(f, c["name"] + "_ppr", float(c["ppr"]))
            if c["unit"]:
                h5_char(f, c["name"] + "_unit", c["unit"])
    with open(path, "r+b") as fp:
        fp.write(v73_header())

    # v7.3, a struct per channel: MATLAB writes a struct as a group with MATLAB_class
    # "struct", one dataset per field
    path = out + "/h5_struct_v73.mat"
    with h5py.File(path, "w", userblock_size=512) as f:
        for c in chans:
            g = f.create_group(c["name"])
            matlab_attr(g, "MATLAB_class", "struct")
            h5_numeric(g, "data", c["data"])
            h5_numeric(g, "fs", fs)
            if c["unit"]:
                h5_char(g, "unit", c["unit"])
            if c["ppr"]:
                h5_numeric(g, "ppr", float(c["ppr"]))
            # the field names, as MATLAB lists them: a variable-length array of chars each
            names = [k for k in ("data", "fs", "unit", "ppr") if k in g]
            fields = np.empty(len(names), dtype=object)
            for i, k in enumerate(names):
                fields[i] = np.array([ch.encode("ascii") for ch in k], dtype="S1")
            g.attrs.create("MATLAB_fields", fields, dtype=h5py.vlen_dtype(np.dtype("S1")))
    with open(path, "r+b") as fp:
        fp.write(v73_header())


if __name__ == "__main__":
    main()
