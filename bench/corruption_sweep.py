#!/usr/bin/python3
"""corruption_sweep: seeded bit flips and truncations of the files gearbench writes and
of the shipped campaign, each run through gearbench, counting crashes, hangs, exit codes
and, for every mutant that reads, whether it read the original's samples.

    /usr/bin/python3 bench/corruption_sweep.py --gearbench build/gearbench \
        [--count 1000] [--seed 1] [--jobs 2] [--timeout 120] [--json out.json] [--quick]

Targets (made fresh in a temporary folder, from the first 0.3 s of the shipped
datasets/campaign/bench/1200rpm_4Nm.h5):
  h5       `gearbench info -o x.h5` (float64, shuffle + deflate 4, fletcher32)
  h5f32    `-o x.h5 --float32 --deflate 6`
  h5raw    `-o x.h5 --deflate 0` (chunked, fletcher32, uncompressed)
  csv      `-o x.csv` (its last line the CRC-32 of every byte before it)
  wav, flac  `-o x.wav|x.flac`, the audio mutated (its sidecar x.*.channels holds the
           audio's CRC-32 and size); wav_sc, flac_sc: the same files, the sidecar mutated
  mat, tdms, uff   `-o x.mat|x.tdms|x.uff`: MAT v5 (deflated; the CRC-32 in its header
           text), TDMS (its last segment the CRC-32), ASCII UFF58 (its last dataset the CRC-32)
  matu, uffb  `-o x.mat --deflate 0`, `-o x.uff --uff-binary` (the same checksums)
  mat73    `-o x.mat --mat-version 7.3` (written by gearbench through HDF5: Fletcher-32 on
           every chunk, checksummed metadata, the whole file checked before it is read)
  mat4     `-o x.mat --mat-version 4` (its last variable the CRC-32 of every byte before it)
  shipped  one recording of the shipped campaign, whole (0.8 MB)
  ini      the shipped campaign.ini, run through `gearbench validate --tests 1200rpm_4Nm`
Each mutant is one flipped bit (85 %; for the HDF5 targets half of the flips fall in
the bytes outside the chunks' data, i.e. the metadata) or a truncation (15 %). A
recording mutant runs `gearbench info M -o copy.h5 --deflate 0` and `gearbench tsa M
--tach tach_worm --ppr 25 --json`; an exit-0 info is compared with the original's copy (channel
names, units, rates, ppr, every sample bit, /meta): "harmless" when equal, "SILENT"
when not. A crash is a signal exit or a sanitizer report; a hang a run past --timeout.
Exit status: 1 when a crash, a hang, or a silent change of a file we wrote with a
checksum (h5, h5f32, h5raw, shipped, csv, wav, flac and their sidecars, mat, matu, mat73,
mat4, tdms, uff, uffb) was found, else 0. --quick: the HDF5 targets, the shipped recording,
mat, mat4, tdms and uff.
"""
import argparse
import collections
import concurrent.futures as cf
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.dirname(HERE)
SHIPPED = os.path.join(SRC, "datasets", "campaign")
SHIPPED_REC = os.path.join(SHIPPED, "bench", "1200rpm_4Nm.h5")
OURS_HDF5 = ("h5", "h5f32", "h5raw", "shipped")
# every file gearbench writes with a checksum: a silent change there is fatal
OURS = OURS_HDF5 + ("csv", "wav", "wav_sc", "flac", "flac_sc", "mat", "matu", "mat73", "mat4", "tdms", "uff",
                    "uffb")
QUICK = OURS_HDF5 + ("mat", "mat4", "tdms", "uff")
# the sidecar targets: the command reads the audio, the mutant is its sidecar
SIDECAR = {"wav_sc": "wav", "flac_sc": "flac"}
# share of the --count mutants per target
WEIGHTS = {"h5": 0.20, "h5f32": 0.12, "h5raw": 0.10, "shipped": 0.15, "mat73": 0.05,
           "wav": 0.07, "mat": 0.07, "tdms": 0.08, "uff": 0.08, "ini": 0.08,
           "csv": 0.07, "flac": 0.05, "wav_sc": 0.02, "flac_sc": 0.02, "matu": 0.03, "uffb": 0.03,
           "mat4": 0.05}
SANITIZER = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:",
             "ERROR: UndefinedBehaviorSanitizer")


def run(cmd, timeout, cwd, want_stdout=False):
    env = dict(os.environ, GB_NO_PROGRESS="1")
    try:
        p = subprocess.run(cmd, capture_output=True, timeout=timeout, cwd=cwd, env=env)
    except subprocess.TimeoutExpired:
        return ("hang", b"", b"") if want_stdout else ("hang", b"")
    err = p.stderr
    rc = p.returncode
    if rc < 0:
        rc = "signal %d" % -rc
    elif any(s.encode() in err for s in SANITIZER):
        rc = "sanitizer"
    return (rc, err, p.stdout) if want_stdout else (rc, err)


def snapshot(path):
    """Everything a reader gives of a copy.h5: comparable with ==."""
    def val(v):
        if isinstance(v, bytes):
            return v.decode("utf-8", "replace")
        if isinstance(v, np.ndarray):
            return v.tobytes()
        if isinstance(v, float) and v != v:
            return "nan"
        return v.item() if hasattr(v, "item") else v
    with h5py.File(path, "r") as f:
        chans = []
        for k in f["channels"]:
            d = f["channels"][k]
            chans.append((k, d[()].tobytes(), str(d.dtype),
                          sorted((a, val(v)) for a, v in d.attrs.items())))
        meta = sorted((a, val(v)) for a, v in f["meta"].attrs.items()) if "meta" in f else []
    return chans, meta


def h5_metadata_ranges(path, size):
    """Byte ranges of the file outside every chunk's stored data."""
    data = []
    with h5py.File(path, "r") as f:
        for k in f["channels"]:
            d = f["channels"][k]
            if d.chunks is None:
                continue
            for i in range(d.id.get_num_chunks()):
                ci = d.id.get_chunk_info(i)
                data.append((ci.byte_offset, ci.byte_offset + ci.size))
    data.sort()
    out, at = [], 0
    for a, b in data:
        if a > at:
            out.append((at, a))
        at = max(at, b)
    if at < size:
        out.append((at, size))
    return out


def make_targets(g, work, timeout):
    src = os.path.join(work, "src")
    os.makedirs(src)
    targets = {}
    base = ["info", SHIPPED_REC, "--to", "0.3"]
    for name, extra in (("h5", ["-o", "x.h5"]), ("h5f32", ["-o", "x.h5", "--float32", "--deflate", "6"]),
                        ("h5raw", ["-o", "x.h5", "--deflate", "0"]), ("wav", ["-o", "x.wav"]),
                        ("csv", ["-o", "x.csv"]), ("flac", ["-o", "x.flac"]),
                        ("mat", ["-o", "x.mat"]), ("mat73", ["-o", "x.mat", "--mat-version", "7.3"]),
                        ("tdms", ["-o", "x.tdms"]), ("uff", ["-o", "x.uff"]),
                        ("matu", ["-o", "x.mat", "--deflate", "0"]), ("uffb", ["-o", "x.uff", "--uff-binary"]),
                        ("mat4", ["-o", "x.mat", "--mat-version", "4"])):
        d = os.path.join(src, name)
        os.makedirs(d)
        rc, err = run([g] + base + extra, timeout, d)
        if rc != 0:
            sys.exit("corruption_sweep: cannot write the %s target: %s" % (name, err.decode()))
        targets[name] = (d, extra[1])
    d = os.path.join(src, "shipped")
    os.makedirs(d)
    shutil.copy(SHIPPED_REC, os.path.join(d, "x.h5"))
    targets["shipped"] = (d, "x.h5")
    for name, audio in SIDECAR.items():
        targets[name] = targets[audio]
    # the campaign, mirrored so that campaign.ini's relative paths resolve
    d = os.path.join(src, "ini", "datasets", "campaign")
    os.makedirs(os.path.join(d, "bench"))
    shutil.copy(os.path.join(SHIPPED, "campaign.ini"), d)
    for fn in os.listdir(SHIPPED):   # calibration.h5, housing/, README.md
        if fn not in ("campaign.ini", "bench"):
            os.symlink(os.path.join(SHIPPED, fn), os.path.join(d, fn))
    for fn in os.listdir(os.path.join(SHIPPED, "bench")):
        os.symlink(os.path.join(SHIPPED, "bench", fn), os.path.join(d, "bench", fn))
    for fn in os.listdir(os.path.join(SRC, "datasets")):
        if fn != "campaign":
            os.symlink(os.path.join(SRC, "datasets", fn), os.path.join(src, "ini", "datasets", fn))
    targets["ini"] = (d, "campaign.ini")
    return targets


def baseline(g, name, d, fn, timeout):
    """What the unmutated file gives: info's copy and tsa's JSON."""
    if name == "ini":
        rc, err = run([g, "validate", fn, "--tests", "1200rpm_4Nm", "--no-report", "--quiet", "-o", "out"],
                      timeout, d)
        if rc != 0:
            sys.exit("corruption_sweep: validate of the campaign failed: %s" % err.decode())
        with open(os.path.join(d, "out", "results.json"), "rb") as f:
            res = f.read()
        shutil.rmtree(os.path.join(d, "out"))
        return {"results": res}
    rc, err = run([g, "info", fn, "-o", "copy.h5", "--deflate", "0"], timeout, d)
    if rc != 0:
        sys.exit("corruption_sweep: info of the %s target failed: %s" % (name, err.decode()))
    snap = snapshot(os.path.join(d, "copy.h5"))
    rc, err, out = run([g, "tsa", fn, "--tach", "tach_worm", "--ppr", "25", "--json"], timeout, d, want_stdout=True)
    if rc != 0:
        sys.exit("corruption_sweep: tsa of the %s target failed: %s" % (name, err.decode()))
    return {"snap": snap, "tsa": tsa_view(out)}


def tsa_view(out):
    """tsa's JSON without the file's path."""
    d = json.loads(out)
    d.pop("path", None)
    return json.dumps(d, sort_keys=True)


def mutate(data, rng, meta_ranges):
    n = len(data)
    if rng.random() < 0.15:
        cut = rng.randrange(n)
        return data[:cut], "truncate %d of %d" % (cut, n)
    if meta_ranges and rng.random() < 0.5:
        total = sum(b - a for a, b in meta_ranges)
        k = rng.randrange(total)
        for a, b in meta_ranges:
            if k < b - a:
                pos = a + k
                break
            k -= b - a
        where = "metadata"
    else:
        pos, where = rng.randrange(n), "anywhere"
    bit = rng.randrange(8)
    b = bytearray(data)
    b[pos] ^= 1 << bit
    return bytes(b), "flip byte %d bit %d (%s)" % (pos, bit, where)


def one(job):
    g, name, d, fn, base, timeout, idx, data, what = job
    w = tempfile.mkdtemp(prefix="m%d_" % idx, dir=os.path.dirname(d) if name != "ini" else os.path.dirname(os.path.dirname(os.path.dirname(d))))
    try:
        if name == "ini":
            camp = os.path.join(w, "datasets", "campaign")
            shutil.copytree(os.path.dirname(d), os.path.join(w, "datasets"), symlinks=True)
            with open(os.path.join(camp, fn), "wb") as f:
                f.write(data)
            rc, err = run([g, "validate", fn, "--tests", "1200rpm_4Nm", "--no-report", "--quiet", "-o", "out"],
                          timeout, camp)
            res = {"validate": rc}
            if rc == 0:
                with open(os.path.join(camp, "out", "results.json"), "rb") as f:
                    res["same"] = f.read() == base["results"]
            return name, idx, what, res, err[-300:].decode("utf-8", "replace")
        for side in os.listdir(d):   # the sidecars (and the audio of a sidecar target)
            if side.startswith(fn) and side != "copy.h5":
                shutil.copy(os.path.join(d, side), w)
        m = os.path.join(w, fn + ".channels" if name in SIDECAR else fn)
        with open(m, "wb") as f:
            f.write(data)
        rc, err = run([g, "info", fn, "-o", "copy.h5", "--deflate", "0"], timeout, w)
        res = {"info": rc}
        if rc == 0:
            try:
                res["same"] = snapshot(os.path.join(w, "copy.h5")) == base["snap"]
            except Exception as e:   # a copy h5py cannot read is a failure of ours
                res["same"] = False
                err += (" copy unreadable: %s" % e).encode()
        rc2, err2, out2 = run([g, "tsa", fn, "--tach", "tach_worm", "--ppr", "25", "--json"], timeout, w, want_stdout=True)
        res["tsa"] = rc2
        if rc2 == 0:
            try:
                res["tsa_same"] = tsa_view(out2) == base["tsa"]
            except ValueError:
                res["tsa_same"] = False
        return name, idx, what, res, (err + b" | " + err2)[-300:].decode("utf-8", "replace")
    finally:
        shutil.rmtree(w, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--gearbench", required=True)
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--json")
    ap.add_argument("--quick", action="store_true",
                    help="the HDF5 targets, the shipped recording, mat, mat4, tdms and uff only")
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args()
    g = os.path.abspath(a.gearbench)
    weights = {k: v for k, v in WEIGHTS.items() if not a.quick or k in QUICK}
    wsum = sum(weights.values())
    work = tempfile.mkdtemp(prefix="gb_corrupt_")
    try:
        targets = make_targets(g, work, a.timeout)
        targets = {k: v for k, v in targets.items() if k in weights}
        rng = random.Random(a.seed)
        jobs, bases = [], {}
        names = sorted(weights)
        counts = {k: int(round(a.count * weights[k] / wsum)) for k in names}
        counts[names[0]] += a.count - sum(counts.values())
        for name in names:
            d, fn = targets[name]
            bases[name] = baseline(g, name, d, fn, a.timeout)
            with open(os.path.join(d, fn + ".channels" if name in SIDECAR else fn), "rb") as f:
                data = f.read()
            meta = h5_metadata_ranges(os.path.join(d, fn), len(data)) if name in OURS_HDF5 else None
            for i in range(counts[name]):
                mdata, what = mutate(data, rng, meta)
                jobs.append((g, name, d, fn, bases[name], a.timeout, len(jobs), mdata, what))
        per = collections.defaultdict(lambda: collections.Counter())
        bad = []
        with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            for name, idx, what, res, err in ex.map(one, jobs):
                c = per[name]
                c["mutants"] += 1
                for cmd in ("info", "tsa", "validate"):
                    if cmd in res:
                        rc = res[cmd]
                        c["%s exit %s" % (cmd, rc)] += 1
                        if not isinstance(rc, int):
                            c["crash" if rc != "hang" else "hang"] += 1
                            bad.append((name, idx, what, cmd, rc, err))
                rc = res.get("info", res.get("validate"))
                kind = "truncate" if what.startswith("truncate") else \
                    "flip-metadata" if what.endswith("(metadata)") else "flip"
                c[kind] += 1
                if rc in (65, 66):
                    c["detected"] += 1
                    c[kind + " detected"] += 1
                elif rc == 0 and res.get("same"):
                    c["harmless"] += 1
                    c[kind + " harmless"] += 1
                elif rc == 0:
                    c["SILENT"] += 1
                    bad.append((name, idx, what, "info", "read other samples", err))
                elif isinstance(rc, int):
                    c["refused, other code"] += 1
                if res.get("tsa") == 0 and not res.get("tsa_same"):
                    c["tsa SILENT"] += 1
                    bad.append((name, idx, what, "tsa", "gave another result", err))
                if a.verbose:
                    print(name, idx, what, res, err.strip()[:160], flush=True)
        total = collections.Counter()
        print("corruption sweep: %d mutants, seed %d, %s" % (len(jobs), a.seed, g))
        for name in names:
            c = per[name]
            total.update(c)
            print("  %-8s %s" % (name, ", ".join("%s %d" % kv for kv in sorted(c.items()))))
        print("  total    mutants %d, crashes %d, hangs %d, detected %d, harmless %d, silent %d (%d in the "
              "files we write with a checksum), tsa silent %d (%d)"
              % (total["mutants"], total["crash"], total["hang"], total["detected"], total["harmless"],
                 total["SILENT"], sum(per[k]["SILENT"] for k in OURS), total["tsa SILENT"],
                 sum(per[k]["tsa SILENT"] for k in OURS)))
        for b in bad:
            # a silent change of a file without checksums (the campaign's INI) is what
            # that format allows: listed, not fatal
            fatal_one = b[0] in OURS or b[4] in ("hang", "sanitizer") or str(b[4]).startswith("signal")
            print("  %s %s #%d %s: %s %s: %s" % (("!!",) + b if fatal_one else ("  ",) + b))
        if a.json:
            with open(a.json, "w") as f:
                json.dump({"seed": a.seed, "count": len(jobs), "gearbench": g,
                           "targets": {k: dict(per[k]) for k in names}, "problems": bad}, f, indent=1)
        fatal = total["crash"] + total["hang"] + sum(per[k]["SILENT"] + per[k]["tsa SILENT"] for k in OURS)
        return 1 if fatal else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
