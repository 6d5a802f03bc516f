#!/usr/bin/python3
"""An independent reading and measurement chain for real bench recordings, in numpy/scipy
(and h5py), to compare gearbench's figures with (docs/real-recordings.md).

It reads the file straight from its original format, with its own readers:
- MATLAB MAT v5 (scipy.io): every variable of the stream, duplicates included (the later
  one wins, as MATLAB's load does, and the duplicate is reported); a numeric vector is a
  channel; a 1x1 struct's numeric vector fields are channels STRUCT.FIELD; the rate from a
  top-level scalar fs/Fs/sample_rate/sr (or dt), else from a struct field SampFreq/fs/...
  (or XInc/dt/increment); a MATLAB timetable object (what the Data Acquisition Toolbox's
  read() returns, saved by save()) is decoded from the file's subsystem (the MCOS
  FileWrapper__ object): its variables, units, and the rate from its row times;
- MAT v7.3 (h5py): numeric datasets at the root;
- UFF dataset 58 (ASCII) and 58b (binary): one channel per record, named by its ID line,
  the rate from the abscissa increment, the unit from the ordinate label;
- the gearbench-recording HDF5 (h5py).

Then the chain, the plain way (this is the reference, not a copy of gearbench's):
tach edges by threshold crossing with linear interpolation between the two samples
(rising or falling, a Schmitt trigger with a hysteresis band), the speed of every pulse
interval and of every revolution, the analysed span (given, or the longest run of whole
revolutions whose per-revolution speed varies by less than --max-variation peak to peak
over the mean), theta at the edges (2 pi k / ppr) and t(theta) as a cubic spline through
them, each channel by a cubic spline of its samples at the S uniform angles of every
revolution of the span, the TSA (mean over the revolutions), rfft / S * 2 amplitudes.
No anti-alias filter and no pulse repair: choose S so that S/2 orders cover the band of
the channel at the lowest speed, or compare only orders well below where the content is.

usage:
  real_recording.py describe FILE [--rate HZ] [--json]
  real_recording.py tach FILE --tach CH --ppr N [--falling] [--threshold V]
        [--hysteresis F] [--rate HZ] [--channels a,b] [--samples-per-rev S]
        [--orders 1,2,3] [--from S] [--to S] [--max-variation F] [--skip-edges N]
        [--json]
  real_recording.py to-h5 FILE OUT.h5 [--rate HZ] [--ppr CH=N]... [--unit CH=U]...
        [--channels a,b] [--from S] [--to S]
  real_recording.py wheel FILE --tach CH --ppr N [--tol F] [--from S] [--to S] [--json]
        (the code wheel's repeating line pattern: its lag, the lines seen once)
  real_recording.py probe DIR      (writes tiny MAT v5 / UFF58 / TDMS files of known content)
  real_recording.py selftest       (the chain on a synthesised MAT v5 of known answer)
"""
import argparse
import io
import json
import sys
import warnings

import numpy as np

RATE_NAMES = ("fs", "Fs", "FS", "sample_rate", "samplerate", "SampleRate", "sr", "SampFreq",
              "sampling_rate", "SamplingRate")
DT_NAMES = ("dt", "Dt", "XInc", "increment", "wf_increment")


# ---- readers -----------------------------------------------------------------------
class Recording:
    def __init__(self, fmt):
        self.fmt = fmt
        self.channels = {}   # name -> dict(data, rate, unit, ppr)
        self.notes = []      # what the reader met on the way (duplicates, objects, ...)

    def add(self, name, data, rate=None, unit="", ppr=0):
        self.channels[name] = {"data": np.asarray(data, dtype=np.float64).ravel(),
                               "rate": rate, "unit": unit, "ppr": ppr}


def sniff(path):
    with open(path, "rb") as f:
        head = f.read(1024)
    if head[:8] == b"\x89HDF\r\n\x1a\n":
        return "hdf5"
    if head[:10] == b"MATLAB 5.0" or head[:10] == b"MATLAB 7.3":
        ver = head[124:126]
        endian = head[126:128]
        v = int.from_bytes(ver, "little" if endian == b"IM" else "big")
        return "mat73" if v == 0x0200 else "mat5"
    lines = [ln.strip() for ln in head.decode("latin1").splitlines() if ln.strip()]
    if len(lines) >= 2 and lines[0] == "-1" and lines[1].split()[0] in ("58", "58b"):
        return "uff"
    return "unknown"


def _scalar(v):
    a = np.asarray(v)
    if a.dtype.kind in "fiu" and a.size == 1:
        return float(a.ravel()[0])
    return None


def _vector(v):
    a = np.asarray(v)
    if a.dtype.kind in "fiub" and a.ndim == 2 and min(a.shape) == 1 and a.size > 1:
        return a.ravel()
    return None


def _decode_timetables(raw, rec):
    """Decode the MCOS subsystem (__function_workspace__) of a MAT v5 file: a MAT stream
    without the 116-byte text, whose single unnamed variable is a struct with field MCOS,
    an opaque object whose 'arr' cell holds the objects' properties."""
    from scipy.io.matlab._mio5 import MatFile5Reader
    fws = raw.tobytes()
    buf = b"MATLAB 5.0 MAT-file".ljust(116, b" ") + b"\x00" * 8 + fws[:4] + fws[8:]
    r = MatFile5Reader(io.BytesIO(buf), struct_as_record=True, squeeze_me=False)
    r.initialize_read()
    r.mat_stream.seek(128)
    hdr, _ = r.read_var_header()
    v = r.read_var_array(hdr, process=True)
    cells = v["MCOS"].flat[0]["arr"].flat[0].ravel()
    found = 0
    for k, c in enumerate(cells):
        if not (isinstance(c, np.ndarray) and c.dtype.names and "varNames" in c.dtype.names
                and "data" in c.dtype.names and "rowTimes" in c.dtype.names):
            continue
        names = [str(n.ravel()[0]) for n in c["varNames"].flat[0].ravel()]
        data = [np.asarray(a).ravel() for a in c["data"].flat[0].ravel()]
        units = ["" for _ in names]
        if "varUnits" in c.dtype.names:
            vu = c["varUnits"].flat[0].ravel()
            units = [str(u.ravel()[0]) if u.size else "" for u in vu] + units[len(vu):]
        # the row times are a duration object: its 'millis' (ms) is the numeric cell of
        # the row count just before the timetable's property struct
        rate = None
        for j in range(k - 1, -1, -1):
            cj = cells[j]
            if isinstance(cj, np.ndarray) and cj.dtype.kind == "f" and cj.size == len(data[0]):
                ms = cj.ravel()
                rate = 1000.0 / float(np.median(np.diff(ms)))
                rec.notes.append("timetable row times: %d samples, %.9g ms step" %
                                 (ms.size, float(np.median(np.diff(ms)))))
                break
        for n, d, u in zip(names, data, units):
            rec.add(n, d, rate, {"Volts": "V"}.get(u, u))
        found += 1
    return found


def read_mat5(path, rate=None):
    import scipy.io as sio
    from scipy.io.matlab._mio5 import varmats_from_mat
    rec = Recording("MAT v5")
    seen = {}
    vars_ = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with open(path, "rb") as f:
            for name, stream in varmats_from_mat(f):
                d = sio.loadmat(stream)
                if name == "" and "__function_workspace__" in d:
                    name = "__function_workspace__"
                vars_.append((name, d.get(name)))
    top_rate = None
    struct_rate = None
    for name, v in vars_:
        seen[name] = seen.get(name, 0) + 1
        if seen[name] == 2:
            rec.notes.append("variable '%s' appears more than once; the last one is used" % name)
    last = {}
    for name, v in vars_:
        last[name] = v
    for name, v in last.items():
        if v is None:
            continue
        s = _scalar(v) if not (isinstance(v, np.ndarray) and v.dtype.names) else None
        if s is not None and name in RATE_NAMES:
            top_rate = s
        elif s is not None and name in DT_NAMES and s > 0:
            top_rate = 1.0 / s
    for name, v in last.items():
        if isinstance(v, np.ndarray) and v.dtype.names and v.size == 1:
            st = v.flat[0]
            for field in v.dtype.names:
                fv = st[field]
                s = _scalar(fv) if isinstance(fv, np.ndarray) and fv.dtype.kind in "fiu" else None
                if s is not None and field in RATE_NAMES:
                    struct_rate = s
                elif s is not None and field in DT_NAMES and s > 0 and struct_rate is None:
                    struct_rate = 1.0 / s
    use_rate = rate or top_rate or struct_rate
    for name, v in last.items():
        if name == "__function_workspace__":
            continue
        if type(v).__name__ == "MatlabOpaque":
            o = v.flat[0]
            rec.notes.append("variable '%s' is a MATLAB %s object (%s)" %
                             (o["s0"].decode(), o["s2"].decode(), o["s1"].decode()))
            continue
        if isinstance(v, np.ndarray) and v.dtype.names and v.size == 1:
            st = v.flat[0]
            for field in v.dtype.names:
                fv = st[field]
                if isinstance(fv, np.ndarray):
                    vec = _vector(fv)
                    if vec is not None:
                        rec.add("%s.%s" % (name, field), vec, use_rate)
            continue
        vec = _vector(v) if isinstance(v, np.ndarray) else None
        if vec is not None:
            rec.add(name, vec, use_rate)
    for name, v in vars_:
        if name == "__function_workspace__" and v is not None:
            n = _decode_timetables(v, rec)
            if n:
                rec.notes.append("%d MATLAB timetable object(s) decoded from the subsystem" % n)
    if rate:
        for c in rec.channels.values():
            c["rate"] = rate
    return rec


def read_mat73(path, rate=None):
    import h5py
    rec = Recording("MAT v7.3")
    with h5py.File(path, "r") as f:
        top = None
        for k in RATE_NAMES:
            if k in f and f[k].size == 1:
                top = float(np.asarray(f[k]).ravel()[0])
        for k, ds in f.items():
            if isinstance(ds, h5py.Dataset) and ds.dtype.kind in "fiu" and ds.size > 1 \
                    and min(ds.shape) == 1:
                rec.add(k, ds[()], rate or top)
    return rec


def read_uff58(path, rate=None):
    """UFF dataset 58 and 58b records (function type 1, time response): the ID line 1 is
    the name, record 8 the abscissa (x0, dx), record 10/11 the units."""
    rec = Recording("UFF58")
    b = open(path, "rb").read()
    pos = 0
    while True:
        i = b.find(b"    -1", pos)
        if i < 0:
            break
        j = b.find(b"\n", i) + 1
        e = b.find(b"\n", j)
        hdr = b[j:e].split()
        if not hdr or hdr[0] not in (b"58", b"58b"):
            pos = j
            continue
        p = e + 1
        lines = []
        for _ in range(11):
            q = b.find(b"\n", p)
            lines.append(b[p:q].decode("latin1").rstrip("\r"))
            p = q + 1
        name = lines[0].strip() or "record%d" % (len(rec.channels) + 1)
        rec6 = lines[6].split()
        ordinate_type, n, even, x0, dx = int(rec6[0]), int(rec6[1]), int(rec6[2]), \
            float(rec6[3].replace("D", "E")), float(rec6[4].replace("D", "E"))
        unit = lines[8][20:].split()[-1] if len(lines[8]) > 20 else ""
        if hdr[0] == b"58b":
            endian = "<" if int(hdr[1]) == 1 else ">"
            nbytes = int(hdr[4])
            dt = {2: "f4", 4: "f8", 5: "c8", 6: "c16"}[ordinate_type]
            data = np.frombuffer(b[p:p + nbytes], dtype=endian + dt)[:n].astype(np.float64)
            pos = p + nbytes
        else:
            q = b.find(b"\n    -1", p)
            txt = b[p:q].decode("latin1").replace("D", "E")
            vals = np.array(txt.split(), dtype=np.float64)
            data = vals[:n]
            pos = q + 1
        if name in rec.channels:
            rec.notes.append("record name '%s' repeats; the later record is named '%s#%d'" %
                             (name, name, len(rec.channels) + 1))
            name = "%s#%d" % (name, len(rec.channels) + 1)
        rec.add(name, data, rate or 1.0 / dx, unit)
        r6 = lines[5].ljust(80)
        rec.notes.append("record '%s': response '%s' node %s dir %s, %d samples, dx %.9g s, "
                         "x0 %g" % (name, r6[31:41].strip(), r6[41:51].strip(),
                                    r6[51:55].strip(), n, dx, x0))
    return rec


def read_gb_h5(path, rate=None):
    import h5py
    rec = Recording("HDF5 gearbench-recording")
    with h5py.File(path, "r") as f:
        for k, ds in f["channels"].items():
            u = ds.attrs.get("unit", "")
            rec.add(k, ds[()], rate or float(ds.attrs["sample_rate"]),
                    u.decode() if isinstance(u, bytes) else str(u), int(ds.attrs.get("ppr", 0)))
    return rec


def read(path, rate=None):
    kind = sniff(path)
    if kind == "mat5":
        return read_mat5(path, rate)
    if kind == "mat73":
        return read_mat73(path, rate)
    if kind == "uff":
        return read_uff58(path, rate)
    if kind == "hdf5":
        return read_gb_h5(path, rate)
    sys.exit("real_recording.py: %s: not a format this script reads" % path)


# ---- the chain ---------------------------------------------------------------------
def edges(x, fs, threshold=None, hysteresis=0.1, falling=False):
    """Edge times (s from the first sample) by linear interpolation across the threshold,
    a crossing counted only after the signal has left the hysteresis band on the other
    side (Schmitt trigger). Returns (times, threshold, (low, high))."""
    lo, hi = np.percentile(x, [2, 98])
    thr = 0.5 * (lo + hi) if threshold is None else threshold
    band = hysteresis * (hi - lo) / 2
    y = -x if falling else x
    t_ = -thr if falling else thr
    above = y > t_
    cand = np.flatnonzero(~above[:-1] & above[1:])        # y[i] <= t < y[i+1]
    if cand.size == 0:
        return np.zeros(0), thr, (lo, hi)
    arm = y < t_ - band                                   # armed below the band
    keep = []
    last = -1
    armed_idx = np.flatnonzero(arm)
    for c in cand:
        # armed if the signal went below the band since the previous kept edge
        k = np.searchsorted(armed_idx, last + 1)
        if k < armed_idx.size and armed_idx[k] <= c:
            keep.append(c)
            last = c
    c = np.array(keep)
    y0, y1 = y[c], y[c + 1]
    return (c + (t_ - y0) / (y1 - y0)) / fs, thr, (lo, hi)


def steady_span(rev_rpm, max_variation):
    """Longest run of consecutive revolutions whose (max - min) / mean < max_variation;
    returns (first, count) in revolutions."""
    best = (0, 0)
    n = len(rev_rpm)
    j = 0
    for i in range(n):
        j = max(j, i)
        while j < n:
            w = rev_rpm[i:j + 1]
            if (w.max() - w.min()) / w.mean() >= max_variation:
                break
            j += 1
        if j - i > best[1]:
            best = (i, j - i)
    return best


def order_spectrum(x, fs, t_edges, ppr, first_rev, revs, S, t0=0.0):
    from scipy.interpolate import CubicSpline
    k0 = first_rev * ppr
    k1 = (first_rev + revs) * ppr
    theta = 2 * np.pi * np.arange(len(t_edges)) / ppr
    t_of_theta = CubicSpline(theta, t_edges)
    grid = theta[k0] + 2 * np.pi * np.arange(revs * S) / S
    tq = t_of_theta(grid)
    i0 = max(int(np.floor((tq[0] - t0) * fs)) - 8, 0)
    i1 = min(int(np.ceil((tq[-1] - t0) * fs)) + 8, len(x))
    ts = t0 + np.arange(i0, i1) / fs
    xs = CubicSpline(ts, x[i0:i1])(tq)
    tsa = xs.reshape(revs, S).mean(axis=0)
    amp = np.abs(np.fft.rfft(tsa)) / S * 2
    amp[0] /= 2
    return tsa, amp[:S // 2], (tq[0], tq[-1]), k1


def cmd_tach(a):
    rec = read(a.file, a.rate)
    if a.tach not in rec.channels:
        sys.exit("no channel '%s' (channels: %s)" % (a.tach, ", ".join(rec.channels)))
    tc = rec.channels[a.tach]
    fs = tc["rate"]
    if not fs:
        sys.exit("channel '%s' has no sample rate: give --rate" % a.tach)
    ppr = a.ppr or tc["ppr"]
    te, thr, levels = edges(tc["data"], fs, a.threshold, a.hysteresis, a.falling)
    te = te[a.skip_edges:]
    out = {"file": a.file, "format": rec.fmt, "tach": a.tach, "ppr": ppr,
           "edge": "falling" if a.falling else "rising", "threshold": thr,
           "levels": list(levels), "edges": int(te.size)}
    if te.size < 2 * ppr + 1:
        sys.exit("only %d edges: fewer than two revolutions" % te.size)
    iv = np.diff(te)
    out["first_edge_s"], out["last_edge_s"] = float(te[0]), float(te[-1])
    pulse_rpm = 60.0 / (ppr * iv)
    out["pulse_rpm_min"], out["pulse_rpm_max"] = float(pulse_rpm.min()), float(pulse_rpm.max())
    med = np.median(iv)
    irregular = np.flatnonzero((iv > 1.5 * med) | (iv < 0.5 * med))
    out["irregular_intervals"] = int(irregular.size)
    out["irregular_at_s"] = [round(float(te[i]), 6) for i in irregular[:10]]
    nrev = (te.size - 1) // ppr
    rev_t = te[np.arange(nrev + 1) * ppr]
    rev_rpm = 60.0 / np.diff(rev_t)
    out["revolutions"] = int(nrev)
    out["rev_rpm_min"], out["rev_rpm_max"] = float(rev_rpm.min()), float(rev_rpm.max())
    out["rev_rpm"] = [round(float(r), 4) for r in rev_rpm]
    # the analysed span: whole revolutions starting at a revolution edge
    if a.from_s is not None or a.to_s is not None:
        lo = -np.inf if a.from_s is None else a.from_s
        hi = np.inf if a.to_s is None else a.to_s
        ok = np.flatnonzero((rev_t[:-1] >= lo) & (rev_t[1:] <= hi))
        first, count = (int(ok[0]), int(ok[-1] - ok[0] + 1)) if ok.size else (0, 0)
    else:
        first, count = steady_span(rev_rpm, a.max_variation)
    if count < 1:
        sys.exit("no whole revolution in the span")
    span = rev_rpm[first:first + count]
    out["span"] = {"first_rev": first, "revolutions": count,
                   "first_edge_s": float(rev_t[first]), "last_edge_s": float(rev_t[first + count]),
                   "mean_rpm": float(60.0 * count / (rev_t[first + count] - rev_t[first])),
                   "rpm_min": float(span.min()), "rpm_max": float(span.max()),
                   "variation": float((span.max() - span.min()) / span.mean())}
    S = a.samples_per_rev
    chans = a.channels.split(",") if a.channels else \
        [n for n, c in rec.channels.items() if n != a.tach and c["ppr"] == 0]
    orders = [int(o) for o in a.orders.split(",")] if a.orders else []
    out["samples_per_rev"] = S
    out["channels"] = {}
    for n in chans:
        c = rec.channels[n]
        tsa, amp, _, _ = order_spectrum(c["data"], c["rate"] or fs, te, ppr, first, count, S)
        top = np.argsort(amp[1:])[::-1][:3] + 1
        out["channels"][n] = {"unit": c["unit"], "mean": float(amp[0]),
                              "orders": {str(o): float(amp[o]) for o in orders if o < S // 2},
                              "top": [[int(o), float(amp[o])] for o in top],
                              "tsa_rms": float(np.sqrt(np.mean((tsa - tsa.mean()) ** 2)))}
    if a.json:
        print(json.dumps(out))
        return
    print("%s (%s): tach %s, ppr %d, %s edges at %.6g (levels %.4g .. %.4g)" %
          (a.file, rec.fmt, a.tach, ppr, out["edge"], thr, levels[0], levels[1]))
    print("edges %d, %.6f .. %.6f s; %d irregular intervals%s" %
          (te.size, te[0], te[-1], irregular.size,
           (" (first at %s s)" % out["irregular_at_s"]) if irregular.size else ""))
    print("speed per pulse interval %.3f .. %.3f rpm; per revolution (%d) %.3f .. %.3f rpm" %
          (pulse_rpm.min(), pulse_rpm.max(), nrev, rev_rpm.min(), rev_rpm.max()))
    sp = out["span"]
    print("span: revolutions %d..%d (%d), %.6f .. %.6f s, mean %.4f rpm, %.4f .. %.4f rpm "
          "(%.2f %%)" % (first, first + count - 1, count, sp["first_edge_s"], sp["last_edge_s"],
                         sp["mean_rpm"], sp["rpm_min"], sp["rpm_max"], 100 * sp["variation"]))
    for n, c in out["channels"].items():
        print("  %s [%s] S=%d: mean %.6g, tsa rms %.6g; top orders %s; %s" %
              (n, c["unit"], S, c["mean"], c["tsa_rms"],
               ", ".join("%d: %.6g" % (o, v) for o, v in c["top"]),
               ", ".join("order %s: %.6g" % kv for kv in c["orders"].items())))


def cmd_wheel(a):
    """The code wheel's own pattern, independently of gearbench's check: each pulse
    interval over the median of the 41 around it; the lag (edges) within 10 % of --ppr at
    which the uneven intervals (more than --tol off 1) repeat best (the mean absolute
    difference of the normalised intervals over the pairs where either is uneven); which
    uneven intervals have their partner a lag earlier or later inside the record (seen
    twice) and which do not (seen once: no check can tell them from faults); the speed of
    every whole revolution of that many edges."""
    from scipy.ndimage import median_filter
    rec = read(a.file, a.rate)
    tc = rec.channels[a.tach]
    fs = tc["rate"]
    x = tc["data"]
    t0 = 0.0
    if a.from_s is not None or a.to_s is not None:
        i0 = int(round((a.from_s or 0.0) * fs))
        i1 = len(x) if a.to_s is None else int(round(a.to_s * fs)) + 1
        x = x[i0:i1]
        t0 = i0 / fs
    te, _, _ = edges(x, fs)
    iv = np.diff(te)
    r = iv / median_filter(iv, size=41, mode="nearest")
    odd = np.abs(r - 1) > a.tol
    ppr = a.ppr
    score = {}
    for L in range(ppr - ppr // 10, ppr + ppr // 10 + 1):
        if L >= r.size:
            break
        m = odd[:-L] | odd[L:]
        if m.sum():
            score[L] = float(np.mean(np.abs(r[:-L][m] - r[L:][m])))
    lags = sorted(score, key=score.get)
    best = lags[0]
    n = r.size
    idx = np.flatnonzero(odd)
    twice = [int(i) for i in idx if (i >= best and abs(r[i] / r[i - best] - 1) <= a.tol / 2) or
             (i + best < n and abs(r[i] / r[i + best] - 1) <= a.tol / 2)]
    once = [int(i) for i in idx if (i < best or i - best < 0) and i + best >= n]
    nrev = (te.size - 1) // best
    rev_rpm = [60.0 / (te[(k + 1) * best] - te[k * best]) for k in range(nrev)]
    out = {"file": a.file, "tach": a.tach, "edges": int(te.size), "ppr_given": ppr,
           "best_lag": int(best), "mismatch_best": score[best],
           "next_lags": [[int(L), score[L]] for L in lags[1:4]],
           "mismatch_at_ppr": score.get(ppr), "uneven": int(idx.size),
           "uneven_repeating": len(twice), "uneven_seen_once": len(once),
           "seen_once_s": [float(te[once[0]]), float(te[once[-1] + 1])] if once else None,
           "rev_rpm": rev_rpm, "first_edge_s": float(te[0]), "time_origin_s": t0}
    if a.json:
        print(json.dumps(out))
        return
    print("%s %s: %d edges; uneven intervals (|r - 1| > %g): %d; they repeat best every %d "
          "edges (mismatch %.3f; next %s; at %d: %s)" %
          (a.file, a.tach, te.size, a.tol, idx.size, best, score[best],
           ", ".join("%d: %.3f" % (L, v) for L, v in out["next_lags"]), ppr,
           "%.3f" % score[ppr] if ppr in score else "-"))
    print("repeating inside the record: %d; seen once only: %d%s" %
          (len(twice), len(once), (" (%.6f .. %.6f s)" % tuple(out["seen_once_s"])) if once else ""))
    print("whole revolutions of %d edges: %s rpm" % (best, ", ".join("%.5f" % v for v in rev_rpm)))


def cmd_describe(a):
    rec = read(a.file, a.rate)
    rows = []
    for n, c in rec.channels.items():
        d = c["data"]
        rows.append({"name": n, "samples": int(d.size), "rate": c["rate"], "unit": c["unit"],
                     "min": float(d.min()), "max": float(d.max()), "mean": float(d.mean()),
                     "rms": float(np.sqrt(np.mean(d ** 2))),
                     "std": float(d.std())})
    if a.json:
        print(json.dumps({"file": a.file, "format": rec.fmt, "notes": rec.notes,
                          "channels": rows}))
        return
    print("%s: %s, %d channels" % (a.file, rec.fmt, len(rows)))
    for note in rec.notes:
        print("  note: " + note)
    for r in rows:
        print("  %-24s %9d samples  %s Hz  [%s]  min %.6g max %.6g mean %.6g rms %.6g" %
              (r["name"], r["samples"], "%.9g" % r["rate"] if r["rate"] else "(no rate)",
               r["unit"], r["min"], r["max"], r["mean"], r["rms"]))


def cmd_to_h5(a):
    import h5py
    rec = read(a.file, a.rate)
    ppr = dict((k, int(v)) for k, v in (p.split("=", 1) for p in a.ppr))
    unit = dict(p.split("=", 1) for p in a.unit)
    names = a.channels.split(",") if a.channels else list(rec.channels)
    with h5py.File(a.out, "w") as f:
        f.attrs["format"] = "gearbench-recording"
        f.attrs["version"] = 1
        g = f.create_group("channels")
        for n in names:
            c = rec.channels[n]
            if not c["rate"]:
                sys.exit("channel '%s' has no sample rate: give --rate" % n)
            d = c["data"]
            i0 = 0 if a.from_s is None else int(np.floor(a.from_s * c["rate"]))
            i1 = d.size if a.to_s is None else min(int(np.ceil(a.to_s * c["rate"])) + 1, d.size)
            ds = g.create_dataset(n.replace("/", "_"), data=d[i0:i1])
            ds.attrs["sample_rate"] = float(c["rate"])
            ds.attrs["unit"] = unit.get(n, c["unit"])
            ds.attrs["ppr"] = int(ppr.get(n, c["ppr"]))
    print("wrote %s: %d channels" % (a.out, len(names)))


def cmd_probe(a):
    """Tiny files of known content in DIR: probe.mat (MAT v5 by scipy: fs = 1000, x = 0..9),
    probe.uff (one UFF58 ASCII record of the same 10 samples at dx 1 ms) and probe.tdms
    (the same as one TDMS channel)."""
    import os
    import scipy.io as sio
    x = np.arange(10, dtype=np.float64)
    sio.savemat(os.path.join(a.dir, "probe.mat"), {"fs": 1000.0, "x": x.reshape(-1, 1)})
    lines = ["    -1", "    58", "probe", "NONE", "01-Jan-24 00:00:00", "NONE", "NONE",
             "    1         0    0         0 probe              1   3 NONE               0   0",
             "         2        10         1  0.00000E+00  1.00000E-03  0.00000E+00",
             "        17    0    0    0 Time                 s                   ",
             "        12    0    0    0 Acceleration         m/s2                ",
             "         0    0    0    0 NONE                 NONE                ",
             "         0    0    0    0 NONE                 NONE                "]
    vals = "".join("%13.5E" % v + ("\n" if k % 6 == 5 else "") for k, v in enumerate(x))
    with open(os.path.join(a.dir, "probe.uff"), "w") as f:
        f.write("\n".join(lines) + "\n" + vals.rstrip("\n") + "\n    -1\n")
    # one TDMS segment (NI's file format description): objects /, /'g', /'g'/'x' with 10
    # doubles and wf_increment 1 ms
    import struct

    def s_(t):
        b = t.encode()
        return struct.pack("<I", len(b)) + b
    meta = struct.pack("<I", 3)
    meta += s_("/") + struct.pack("<I", 0xFFFFFFFF) + struct.pack("<I", 0)
    meta += s_("/'g'") + struct.pack("<I", 0xFFFFFFFF) + struct.pack("<I", 0)
    meta += s_("/'g'/'x'") + struct.pack("<IIIQ", 20, 10, 1, x.size) + struct.pack("<I", 1)
    meta += s_("wf_increment") + struct.pack("<Id", 10, 0.001)
    raw = x.astype("<f8").tobytes()
    lead = b"TDSm" + struct.pack("<IIQQ", 0x0E, 4713, len(meta) + len(raw), len(meta))
    with open(os.path.join(a.dir, "probe.tdms"), "wb") as f:
        f.write(lead + meta + raw)


def cmd_selftest(a):
    """The chain on a synthesised recording of known answer, written as MAT v5 with the
    rate in a struct field: a 100-line tach at 80 rpm +- 0.5 % (0.3 Hz), and a channel of
    orders 3, 10 and 56 (amplitudes 0.5, 0.2, 0.05) plus a non-synchronous 333 Hz line.
    Prints 'selftest ok' or exits 1."""
    import os
    import tempfile
    import scipy.io as sio
    fs, T, ppr = 50000.0, 4.0, 100
    t = np.arange(int(fs * T)) / fs
    f0 = 80.0 / 60
    theta = 2 * np.pi * f0 * (t - 0.005 / (2 * np.pi * 0.3) * np.cos(2 * np.pi * 0.3 * t))
    tach = np.where(np.sin(ppr * theta) >= 0, 5.0, 0.0)
    x = 0.5 * np.cos(3 * theta) + 0.2 * np.cos(10 * theta + 1) + 0.05 * np.cos(56 * theta) \
        + 0.1 * np.sin(2 * np.pi * 333 * t)
    d = tempfile.mkdtemp()
    path = os.path.join(d, "self.mat")
    sio.savemat(path, {"tach": tach.reshape(-1, 1), "acc": x.reshape(-1, 1),
                       "head": {"SampFreq": fs, "Name": "synthetic"}})
    rec = read(path)
    ok = rec.channels["tach"]["rate"] == fs and rec.channels["acc"]["data"].size == t.size
    te, _, _ = edges(rec.channels["tach"]["data"], fs)
    # the true edge times: theta(t) = 2 pi k / ppr at the rising edges (sin crosses 0 up)
    k = np.arange(1, te.size + 1)
    from scipy.optimize import brentq
    th = lambda tt: 2 * np.pi * f0 * (tt - 0.005 / (2 * np.pi * 0.3) * np.cos(2 * np.pi * 0.3 * tt))
    k0 = int(np.round(th(te[0]) * ppr / (2 * np.pi)))
    true = np.array([brentq(lambda tt: th(tt) * ppr / (2 * np.pi) - (k0 + i), te[i] - 1e-3,
                            te[i] + 1e-3) for i in range(0, te.size, 50)])
    err = np.abs(te[::50] - true).max()
    ok &= err < 1.0 / fs            # a linear crossing of a 0/5 V step: within one sample
    nrev = (te.size - 1) // ppr
    tsa, amp, _, _ = order_spectrum(rec.channels["acc"]["data"], fs, te, ppr, 0, nrev, 1024)
    exp = {3: 0.5, 10: 0.2, 56: 0.05}
    rel = {o: amp[o] / v - 1 for o, v in exp.items()}
    ok &= all(abs(r) < 1e-3 for r in rel.values())
    print("selftest: edge error %.3g samples; orders %s; %s" %
          (err * fs, ", ".join("%d: %+.1e" % kv for kv in rel.items()),
           "selftest ok" if ok else "FAILED"))
    if not ok:
        sys.exit(1)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("describe")
    d.add_argument("file")
    d.add_argument("--rate", type=float)
    d.add_argument("--json", action="store_true")
    t = sub.add_parser("tach")
    t.add_argument("file")
    t.add_argument("--tach", required=True)
    t.add_argument("--ppr", type=int, default=0)
    t.add_argument("--falling", action="store_true")
    t.add_argument("--threshold", type=float)
    t.add_argument("--hysteresis", type=float, default=0.1)
    t.add_argument("--rate", type=float)
    t.add_argument("--channels")
    t.add_argument("--samples-per-rev", type=int, default=1024)
    t.add_argument("--orders")
    t.add_argument("--from", dest="from_s", type=float)
    t.add_argument("--to", dest="to_s", type=float)
    t.add_argument("--max-variation", type=float, default=0.10)
    t.add_argument("--skip-edges", type=int, default=0,
                   help="drop the first N edges (to start the revolutions where another "
                        "chain does)")
    t.add_argument("--json", action="store_true")
    h = sub.add_parser("to-h5")
    h.add_argument("file")
    h.add_argument("out")
    h.add_argument("--rate", type=float)
    h.add_argument("--ppr", action="append", default=[])
    h.add_argument("--unit", action="append", default=[])
    h.add_argument("--channels")
    h.add_argument("--from", dest="from_s", type=float)
    h.add_argument("--to", dest="to_s", type=float)
    wh = sub.add_parser("wheel")
    wh.add_argument("file")
    wh.add_argument("--tach", required=True)
    wh.add_argument("--ppr", type=int, required=True)
    wh.add_argument("--tol", type=float, default=0.35)
    wh.add_argument("--rate", type=float)
    wh.add_argument("--from", dest="from_s", type=float)
    wh.add_argument("--to", dest="to_s", type=float)
    wh.add_argument("--json", action="store_true")
    pr = sub.add_parser("probe")
    pr.add_argument("dir")
    sub.add_parser("selftest")
    a = p.parse_args()
    {"describe": cmd_describe, "tach": cmd_tach, "to-h5": cmd_to_h5, "probe": cmd_probe,
     "selftest": cmd_selftest, "wheel": cmd_wheel}[a.cmd](a)


if __name__ == "__main__":
    main()
