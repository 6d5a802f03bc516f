#!/usr/bin/python3
"""Write a long 8-channel bench recording as one k x N MAT matrix (one row a channel, the
layout of DAQ exports that save channels x samples), block by block (never held whole),
for the memory benchmark (bench/bench_memory.sh) and docs/io.md "Memory".

    gen_mat_rows.py OUT.mat SECONDS [--version 4|5] [--compress] [--rate HZ] [--dtype int16|single|double]

The channels are bench/gen_recording.py's (tach_worm, tach_gear, acc_1 .. acc_6, in that
order), as rows 1..8 of an 8 x N matrix `data` (gearbench reads data_1 .. data_8; the
tach data_1 has 25 pulses a revolution: give --ppr 25), beside a scalar `fs`. int16
(the default) holds round(x * 32768) counts, as the WAV does. Written against the
published layout (MathWorks, "MAT-File Format"): level 4, a 20-byte header, the name,
the values column by column; level 5, the 128-byte header, then one miMATRIX element
per variable (array flags, dimensions, name, the real data), or, --compress, each
variable's element as one zlib stream in a miCOMPRESSED element. A level-5 element's
size is 32 bits: the matrix must stay under 4 GB (2 h of int16 is 2.9 GB)."""
import argparse
import os
import struct
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gen_recording import N_CH, block  # noqa: E402

MI = {"int16": (3, 10, 2), "single": (7, 7, 4), "double": (9, 6, 8)}   # miTYPE, mxCLASS, bytes
P4 = {"int16": 3, "single": 1, "double": 0}


def v5_matrix_head(name, dims, cls, mitype, data_bytes):
    """The miMATRIX tag and every part before the data, and the data's tag."""
    nm = name.encode()
    parts = struct.pack("<II", 6, 8) + struct.pack("<II", cls, 0)
    parts += struct.pack("<II", 5, 4 * len(dims)) + struct.pack("<%di" % len(dims), *dims)
    parts += b"\0" * (-len(parts) % 8)
    parts += struct.pack("<II", 1, len(nm)) + nm + b"\0" * (-len(nm) % 8)
    parts += struct.pack("<II", mitype, data_bytes)
    total = len(parts) + data_bytes + (-data_bytes % 8)
    if total >= 2 ** 32:
        raise SystemExit("the matrix is %d bytes: a MAT v5 element holds under 4 GB" % total)
    return struct.pack("<II", 14, total) + parts


def samples(n, rate, dtype):
    rng = np.random.default_rng(1)
    step = 1 << 18
    for i0 in range(0, n, step):
        i1 = min(n, i0 + step)
        x = block(np.arange(i0, i1) / rate, rng)          # frames x 8: column-major 8 x N
        if dtype == "int16":
            yield np.clip(np.round(x * 32768), -32768, 32767).astype("<i2").tobytes()
        elif dtype == "single":
            yield x.astype("<f4").tobytes()
        else:
            yield x.astype("<f8").tobytes()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("seconds", type=float)
    ap.add_argument("--version", type=int, default=5, choices=(4, 5))
    ap.add_argument("--compress", action="store_true")
    ap.add_argument("--rate", type=float, default=25600.0)
    ap.add_argument("--dtype", default="int16", choices=sorted(MI))
    a = ap.parse_args()
    n = int(round(a.seconds * a.rate))
    mitype, cls, es = MI[a.dtype]
    with open(a.out, "wb") as f:
        if a.version == 4:
            f.write(struct.pack("<5i", P4[a.dtype] * 10, N_CH, n, 0, 5) + b"data\0")
            for b in samples(n, a.rate, a.dtype):
                f.write(b)
            f.write(struct.pack("<5i", 0, 1, 1, 0, 3) + b"fs\0" + struct.pack("<d", a.rate))
            return
        text = "MATLAB 5.0 MAT-file, written by gearbench bench/gen_mat_rows.py"
        f.write(text.encode().ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM")
        data_bytes = n * N_CH * es
        head = v5_matrix_head("data", (N_CH, n), cls, mitype, data_bytes)
        pad = b"\0" * (-data_bytes % 8)
        fs = v5_matrix_head("fs", (1, 1), 6, 9, 8) + struct.pack("<d", a.rate)
        if not a.compress:
            f.write(head)
            for b in samples(n, a.rate, a.dtype):
                f.write(b)
            f.write(pad + fs)
            return
        for parts in ((head, samples(n, a.rate, a.dtype), pad), (fs, iter(()), b"")):
            at = f.tell()
            f.write(struct.pack("<II", 15, 0))
            z = zlib.compressobj(1)
            f.write(z.compress(parts[0]))
            for b in parts[1]:
                f.write(z.compress(b))
            f.write(z.compress(parts[2]) + z.flush())
            end = f.tell()
            if end - at - 8 >= 2 ** 32:
                raise SystemExit("the compressed matrix is over 4 GB")
            f.seek(at + 4)
            f.write(struct.pack("<I", end - at - 8))
            f.seek(end)


if __name__ == "__main__":
    main()
