#!/usr/bin/python3
"""Write bench/gen_recording.py's 8 channels as Ogg Vorbis or MPEG layer III through
libsndfile (cffi), block by block, with the same sidecar; and, with --seek-check, measure
what a seek costs in such a file and whether the samples read after a seek are those of
the forward read (docs/io.md "Memory": why Ogg and MPEG are read whole).

    gen_compressed_audio.py OUT.ogg|OUT.mp3 SECONDS [--rate HZ]
    gen_compressed_audio.py --seek-check FILE
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gen_recording import N_CH, block, write_sidecar  # noqa: E402

import cffi  # noqa: E402

ffi = cffi.FFI()
ffi.cdef("""typedef struct { int64_t frames; int samplerate, channels, format, sections, seekable; } SF_INFO;
            void *sf_open(const char *path, int mode, SF_INFO *info);
            int64_t sf_writef_short(void *sf, const short *p, int64_t frames);
            int64_t sf_readf_double(void *sf, double *p, int64_t frames);
            int64_t sf_seek(void *sf, int64_t frames, int whence);
            int sf_close(void *sf); const char *sf_strerror(void *sf);""")
lib = ffi.dlopen("libsndfile.so.1")
FORMATS = {".ogg": 0x200000 | 0x0060, ".mp3": 0x230000 | 0x0082}   # OGG|VORBIS, MPEG|LAYER_III


def write(path, seconds, rate):
    info = ffi.new("SF_INFO *")
    info.samplerate, info.channels = int(rate), N_CH
    info.format = FORMATS[os.path.splitext(path)[1]]
    sf = lib.sf_open(path.encode(), 0x20, info)
    if sf == ffi.NULL:
        raise SystemExit("libsndfile cannot write %s: %s" % (path, ffi.string(lib.sf_strerror(ffi.NULL)).decode()))
    n = int(round(seconds * rate))
    rng = np.random.default_rng(1)
    step = 1 << 18
    for i0 in range(0, n, step):
        i1 = min(n, i0 + step)
        x = np.ascontiguousarray(np.clip(np.round(block(np.arange(i0, i1) / rate, rng) * 32768),
                                         -32768, 32767).astype(np.int16))
        if lib.sf_writef_short(sf, ffi.cast("short *", x.ctypes.data), i1 - i0) != i1 - i0:
            raise SystemExit("cannot write %s" % path)
    lib.sf_close(sf)
    write_sidecar(path)


def seek_check(path):
    info = ffi.new("SF_INFO *")
    sf = lib.sf_open(path.encode(), 0x10, info)
    if sf == ffi.NULL:
        raise SystemExit("cannot open %s" % path)
    frames, nch = info.frames, info.channels
    B = 65536
    buf = np.empty(B * nch)
    p = ffi.cast("double *", buf.ctypes.data)
    # the forward read: a few blocks kept for the comparison
    marks = sorted({0, frames // 3 // B * B, frames // 2 // B * B, (frames - 2 * B) // B * B})
    want = {}
    t0 = time.process_time()
    for f in range(0, frames, B):
        got = lib.sf_readf_double(sf, p, min(B, frames - f))
        if f in marks:
            want[f] = buf[:got * nch].copy()
    forward = time.process_time() - t0
    print("%s: %d frames x %d channels, seekable %d; forward read %.2f s CPU" % (path, frames, nch,
                                                                                 info.seekable, forward))
    for f in reversed(marks):
        t0 = time.process_time()
        r = lib.sf_seek(sf, f, 0)
        got = lib.sf_readf_double(sf, p, min(B, frames - f))
        dt = time.process_time() - t0
        same = r == f and np.array_equal(buf[:got * nch], want[f])
        diff = np.max(np.abs(buf[:got * nch] - want[f])) if got * nch == want[f].size else float("nan")
        print("  seek to frame %d (backward) + read %d: %.3f s CPU, %s (max difference %.3g)"
              % (f, B, dt, "the forward read's samples" if same else "DIFFERENT samples", diff))
    lib.sf_close(sf)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("path")
    ap.add_argument("seconds", type=float, nargs="?")
    ap.add_argument("--rate", type=float, default=25600.0)
    ap.add_argument("--seek-check", action="store_true")
    a = ap.parse_args()
    if a.seek_check:
        seek_check(a.path)
    else:
        write(a.path, a.seconds, a.rate)


if __name__ == "__main__":
    main()
