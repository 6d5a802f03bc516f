#!/usr/bin/python3
"""Write a long 8-channel bench recording block by block (never held whole), for the
memory benchmark (bench/bench_memory.sh) and the memory table of docs/io.md.

    gen_recording.py OUT.wav|OUT.flac|OUT.h5 SECONDS [--rate HZ] [--deflate N]

Channels: tach_worm (a 25-pulse tape at 1200 rpm with a slow 2 % speed wobble, 0/4.5 V),
tach_gear (60 pulses per revolution of a 30-tooth gear driven by a 1-start worm), then
acc_1 .. acc_6 (orders 1..4 of the worm shaft's angle, a different mix each, plus
seeded Gaussian noise). WAV: 16-bit PCM with a sidecar OUT.wav.channels (the tach at
scale 5, the accelerometers at 98.1 m/s^2 full scale); FLAC: the same 16-bit samples and
sidecar, encoded by libsndfile (through cffi) block by block; HDF5: a gearbench-recording
with float64 chunked datasets (deflate level N, default 0 = none)."""
import argparse
import numpy as np

PPR, RPM, N_CH = 25, 1200.0, 8
GEAR_TEETH, GEAR_PPR = 30, 60
NAMES = ["tach_worm", "tach_gear"] + ["acc_%d" % k for k in range(1, N_CH - 1)]


def block(t, rng):
    """The 8 channels at times t (s), as normalised values in [-1, 1)."""
    f = RPM / 60.0
    # theta(t) = 2 pi f (t - 0.02 / (2 pi 0.1) cos(2 pi 0.1 t)): speed f (1 + 0.02 sin)
    theta = 2 * np.pi * f * (t - 0.02 / (2 * np.pi * 0.1) * np.cos(2 * np.pi * 0.1 * t))
    out = np.empty((t.size, N_CH))
    out[:, 0] = np.where(np.mod(theta * PPR / (2 * np.pi), 1.0) < 0.5, 0.9, 0.0)
    out[:, 1] = np.where(np.mod(theta / GEAR_TEETH * GEAR_PPR / (2 * np.pi), 1.0) < 0.5, 0.9, 0.0)
    for c in range(2, N_CH):
        s = np.zeros_like(t)
        for k in range(1, 5):
            s += 0.05 / k * np.sin(k * theta + 0.3 * c * k)
        out[:, c] = s + 0.01 * rng.standard_normal(t.size)
    return out


def write_wav(path, seconds, rate):
    n = int(round(seconds * rate))
    data_bytes = n * N_CH * 2
    if data_bytes + 36 >= 2**32:
        raise SystemExit("too long for a 16-bit 8-channel WAV (4 GB): use .h5")
    rng = np.random.default_rng(1)
    with open(path, "wb") as f:
        f.write(b"RIFF" + (36 + data_bytes).to_bytes(4, "little") + b"WAVE")
        f.write(b"fmt " + (16).to_bytes(4, "little") + (1).to_bytes(2, "little") +
                N_CH.to_bytes(2, "little") + int(rate).to_bytes(4, "little") +
                (int(rate) * N_CH * 2).to_bytes(4, "little") + (N_CH * 2).to_bytes(2, "little") +
                (16).to_bytes(2, "little"))
        f.write(b"data" + data_bytes.to_bytes(4, "little"))
        step = 1 << 20
        for i0 in range(0, n, step):
            i1 = min(n, i0 + step)
            x = block(np.arange(i0, i1) / rate, rng)
            f.write(np.clip(np.round(x * 32768), -32768, 32767).astype("<i2").tobytes())
    with open(path + ".channels", "w") as f:
        f.write("# name unit scale [ppr]\n")
        f.write("tach_worm V 5 %d\n" % PPR)
        f.write("tach_gear V 5 %d\n" % GEAR_PPR)
        for name in NAMES[2:]:
            f.write("%s m/s^2 98.1\n" % name)


def write_sidecar(path):
    with open(path + ".channels", "w") as f:
        f.write("# name unit scale [ppr]\n")
        f.write("tach_worm V 5 %d\n" % PPR)
        f.write("tach_gear V 5 %d\n" % GEAR_PPR)
        for name in NAMES[2:]:
            f.write("%s m/s^2 98.1\n" % name)


def write_flac(path, seconds, rate):
    import cffi
    ffi = cffi.FFI()
    ffi.cdef("""typedef struct { int64_t frames; int samplerate, channels, format, sections, seekable; } SF_INFO;
                void *sf_open(const char *path, int mode, SF_INFO *info);
                int64_t sf_writef_short(void *sf, const short *p, int64_t frames);
                int sf_close(void *sf); const char *sf_strerror(void *sf);""")
    lib = ffi.dlopen("libsndfile.so.1")
    info = ffi.new("SF_INFO *")
    info.samplerate, info.channels, info.format = int(rate), N_CH, 0x170000 | 0x0002   # FLAC, PCM_16
    sf = lib.sf_open(path.encode(), 0x20, info)   # SFM_WRITE
    if sf == ffi.NULL:
        raise SystemExit("libsndfile cannot write %s: %s" % (path, ffi.string(lib.sf_strerror(ffi.NULL)).decode()))
    n = int(round(seconds * rate))
    rng = np.random.default_rng(1)
    step = 1 << 20
    for i0 in range(0, n, step):
        i1 = min(n, i0 + step)
        x = np.ascontiguousarray(np.clip(np.round(block(np.arange(i0, i1) / rate, rng) * 32768),
                                         -32768, 32767).astype(np.int16))
        if lib.sf_writef_short(sf, ffi.cast("short *", x.ctypes.data), i1 - i0) != i1 - i0:
            raise SystemExit("cannot write %s" % path)
    lib.sf_close(sf)
    write_sidecar(path)


def write_h5(path, seconds, rate, deflate):
    import h5py
    n = int(round(seconds * rate))
    rng = np.random.default_rng(1)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "gearbench-recording"
        f.attrs["version"] = 1
        g = f.create_group("channels")
        kw = dict(chunks=(65536,))
        if deflate > 0:
            kw.update(compression="gzip", compression_opts=deflate)
        ds = [g.create_dataset(nm, shape=(n,), dtype="<f8", **kw) for nm in NAMES]
        for d, nm in zip(ds, NAMES):
            d.attrs["sample_rate"] = float(rate)
            d.attrs["unit"] = "V" if nm.startswith("tach") else "m/s^2"
        ds[0].attrs["ppr"] = np.int32(PPR)
        ds[1].attrs["ppr"] = np.int32(GEAR_PPR)
        step = 1 << 20
        for i0 in range(0, n, step):
            i1 = min(n, i0 + step)
            x = block(np.arange(i0, i1) / rate, rng)
            for c in range(N_CH):
                ds[c][i0:i1] = x[:, c] * (5.0 if c < 2 else 98.1)
        m = f.create_group("meta")
        m.attrs["speed_rpm"] = RPM


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("seconds", type=float)
    ap.add_argument("--rate", type=float, default=25600.0)
    ap.add_argument("--deflate", type=int, default=0)
    a = ap.parse_args()
    if a.out.endswith(".wav"):
        write_wav(a.out, a.seconds, a.rate)
    elif a.out.endswith(".flac"):
        write_flac(a.out, a.seconds, a.rate)
    else:
        write_h5(a.out, a.seconds, a.rate, a.deflate)


if __name__ == "__main__":
    main()
