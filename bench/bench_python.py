#!/usr/bin/python3
"""bench_python: the measurement chain called from Python (the gearbench package,
python/) against the C chain, on the recording `make bench` times the chain on: the
60 s, 8-channel, 25.6 kHz HDF5 file bench_chain synthesises (tach_worm 25 ppr,
tach_gear 215 ppr, six accelerometers), made here by running bench_chain --keep.

Figures (CPU seconds, best of --repeat, one core, the runs interleaved):
  C, its own process   bench_chain's gb_chain_run_file (a C program, static library)
  C, this process      lib.gb_chain_run_file through cffi and nothing else: the C chain
                       in the shared library, no Python work around it
  Python               gearbench.chain(path, "tach_worm"): options from keywords, the
                       call, a ChainResult with numpy views of every TSA, order spectrum
                       and the angle grid, each channel's index read
and the same from memory (gearbench.read + gearbench.chain against gb_recording_read +
gb_chain_run). Target: Python costs at most 10 % over the C chain (ratio <= 1.10).
The TSAs Python returns are checked to be the C chain's bits.

usage: bench_python.py [--build DIR] [--seconds S] [--repeat N] [--keep DIR]
Needs DIR/libgearbench.so (or $GEARBENCH_LIBRARY) and DIR/bench_chain."""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
TARGET = 1.10


def cpu():
    return time.process_time()


def timed(fn, timings):
    """Run fn once, append its (CPU, wall) seconds to timings."""
    w0, c0 = time.perf_counter(), cpu()
    out = fn()
    c, w = cpu() - c0, time.perf_counter() - w0
    timings.append((c, w))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--keep", default=None)
    a = ap.parse_args()
    if "GEARBENCH_LIBRARY" not in os.environ:
        so = os.path.join(a.build, "libgearbench.so")
        if os.path.exists(so):
            os.environ["GEARBENCH_LIBRARY"] = so
    sys.path.insert(0, os.path.join(ROOT, "python"))
    import numpy as np
    import gearbench as gb
    from gearbench import ffi, lib

    d = a.keep or tempfile.mkdtemp(prefix="bench_python.")
    os.makedirs(d, exist_ok=True)
    try:
        # the recording, and the C program's own figure on it
        p = subprocess.run([os.path.join(a.build, "bench_chain"), "--seconds", "%g" % a.seconds,
                            "--keep", d, "--repeat", str(a.repeat), "--no-python"],
                           capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit("bench_python: bench_chain failed:\n" + p.stderr)
        m = re.search(r"gb_chain_run_file\s+([0-9.]+) s\s+([0-9.]+) s", p.stdout)
        c_prog_wall, c_prog_cpu = float(m.group(1)), float(m.group(2))
        m = re.search(r"total read \+ chain\s+([0-9.]+) s\s+([0-9.]+) s", p.stdout)
        c_prog_mem_cpu = float(m.group(2))
        path = os.path.join(d, "bench_%gs.h5" % a.seconds)
        try:
            os.sched_setaffinity(0, {os.sched_getcpu()})
        except (AttributeError, OSError):
            pass

        bpath = path.encode()

        def c_file(keep_tsa=False):
            o = ffi.new("gb_chain_options *")
            lib.gb_chain_options_init(o)
            name = ffi.new("char[]", b"tach_worm")
            o.tach = name
            r = lib.gb_chain_run_file(bpath, ffi.NULL, o)
            if r == ffi.NULL:
                raise gb._lib.error()
            tsa = [ffi.unpack(r.channels[i].tsa, r.samples_per_rev) for i in range(r.n_channels)] \
                if keep_tsa else None
            lib.gb_chain_result_destroy(r)
            return tsa

        def py_file():
            res = gb.chain(path, "tach_worm")
            _ = [c.index for c in res.channels.values()]
            return res

        def c_mem():
            rec = lib.gb_recording_read(bpath, ffi.NULL)
            o = ffi.new("gb_chain_options *")
            lib.gb_chain_options_init(o)
            name = ffi.new("char[]", b"tach_worm")
            o.tach = name
            r = lib.gb_chain_run(rec, o)
            lib.gb_chain_result_destroy(r)
            lib.gb_recording_destroy(rec)

        def py_mem():
            res = gb.chain(gb.read(path), "tach_worm")
            _ = [c.index for c in res.channels.values()]
            return res

        ref = c_file(keep_tsa=True)
        res = py_file()
        for k, c in enumerate(res.channels.values()):
            if not np.array_equal(c.tsa, np.array(ref[k])):
                sys.exit("bench_python: the TSA of '%s' from Python differs from the C chain's" % c.name)
        t = {k: [] for k in ("c_file", "py_file", "c_mem", "py_mem")}
        runs = [("c_file", c_file), ("py_file", py_file), ("c_mem", c_mem), ("py_mem", py_mem)]
        for i in range(a.repeat):     # interleaved, the order reversed every other time
            for k, fn in (runs if i % 2 == 0 else runs[::-1]):
                timed(fn, t[k])
        b = {k: (min(x[0] for x in v), min(x[1] for x in v)) for k, v in t.items()}
        # Python's own work, without the chain: the options from keywords and the
        # ChainResult (numpy views) over a result the C chain made
        from gearbench.analysis import _chain_options, ChainResult
        own = []
        for _ in range(a.repeat):
            o, keep = _chain_options("tach_worm")
            r = lib.gb_chain_run_file(bpath, ffi.NULL, o)
            w0 = time.perf_counter()
            for _ in range(100):
                o2, keep2 = _chain_options("tach_worm")
            w_opt = (time.perf_counter() - w0) / 100
            w0 = time.perf_counter()
            cr = ChainResult(r)
            _ = [c.index for c in cr.channels.values()]
            own.append(w_opt + time.perf_counter() - w0)
            del cr
        own_s = min(own)
        r_in = b["py_file"][0] / b["c_file"][0]
        r_prog = b["py_file"][0] / c_prog_cpu
        r_mem = b["py_mem"][0] / b["c_mem"][0]
        print("bench_python: %g s, 8 channels at 25600 Hz (%s, %d revolutions, %d channels), library %s"
              % (a.seconds, os.path.basename(path), res.revolutions, len(res.channels), gb.library_path))
        print("the chain straight from the file, gb_chain_run_file (CPU s, best of %d; wall s):" % a.repeat)
        print("  C, bench_chain (own process)   %8.4f s  %8.4f s" % (c_prog_cpu, c_prog_wall))
        print("  C, cffi call only (this proc.) %8.4f s  %8.4f s" % b["c_file"])
        print("  Python gearbench.chain(path)   %8.4f s  %8.4f s" % b["py_file"])
        print("  ratio Python / C in-process    %8.3f    target <= %.2f: %s" %
              (r_in, TARGET, "met" if r_in <= TARGET else "NOT met"))
        print("  ratio Python / C program       %8.3f    target <= %.2f: %s" %
              (r_prog, TARGET, "met" if r_prog <= TARGET else "NOT met"))
        print("  Python's own work per call     %8.1f us (options + result views): %.3f %% of the C chain"
              % (own_s * 1e6, 100.0 * own_s / b["c_file"][0]))
        print("from memory, read + chain (CPU s, best of %d):" % a.repeat)
        print("  C, bench_chain (own process)   %8.4f s" % c_prog_mem_cpu)
        print("  C, cffi calls only             %8.4f s" % b["c_mem"][0])
        print("  Python read() + chain(rec)     %8.4f s  ratio %.3f, target <= %.2f: %s" %
              (b["py_mem"][0], r_mem, TARGET, "met" if r_mem <= TARGET else "NOT met"))
        print("  (TSAs from Python: the C chain's bits, checked)")
    finally:
        if a.keep is None:
            shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    main()
