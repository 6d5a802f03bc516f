#!/usr/bin/python3
"""Why `resample` has a filter of its own (docs/angle.md "The streamed filter",
docs/robustness.md "Bounded memory"): the chain's order-domain anti-alias filter (what
`tsa` applies to the TSA, and gb_chain_run to a kept signal) is an ideal low-pass over the whole
R revolutions (the r2c of R M fine points, bins up to R S / 2 kept, the c2r of R S:
src/chain/chain.c, decimator_run), a circular filter whose impulse response (a Dirichlet
kernel) decays as 1/m. A blockwise (overlap-save) version, blocks of Rb revolutions each
filtered the same way with Ro revolutions of overlap on both sides (and the far end of the
signal beside each end, as the circular filter sees it), differs from it by about
1/sqrt(Ro) of the content near S/2, nowhere near rounding. This measures it on white
noise (content on both sides of S/2, as a noisy accelerometer's fine grid has). The
streamed filter of `resample` (src/dsp/order_filter.c) is therefore a fixed FIR, not a
blockwise copy of the ideal one: its own blocks give its own output to rounding
(python/tests/test_order_filter.py).

    blockwise_filter_check.py
"""
import numpy as np

S, M, R = 64, 150, 600


def whole(x, revs):
    n_out = revs * S
    spec = np.fft.rfft(x)[: n_out // 2 + 1]
    return np.fft.irfft(spec, n_out) * n_out / x.size


def blockwise(x, rb, ro):
    xx = np.concatenate([x, x, x])            # the circular filter's view of the ends
    out = np.zeros(R * S)
    for r0 in range(0, R, rb):
        r1 = min(R, r0 + rb)
        seg = whole(xx[(r0 - ro + R) * M:(r1 + ro + R) * M], r1 - r0 + 2 * ro)
        out[r0 * S:r1 * S] = seg[ro * S:ro * S + (r1 - r0) * S]
    return out


def main():
    x = np.random.default_rng(1).standard_normal(R * M)
    ref = whole(x, R)
    print("S = %d, M = %d, R = %d; difference / peak of the whole-signal filter's output" % (S, M, R))
    for rb, ro in ((64, 8), (64, 32), (128, 64), (64, 128)):
        d = np.abs(blockwise(x, rb, ro) - ref) / np.abs(ref).max()
        print("  blocks of %3d revolutions, overlap %3d: max %.2e, rms %.2e" % (rb, ro, d.max(),
                                                                             np.sqrt(np.mean(d ** 2))))
    D = np.abs(np.fft.rfft(blockwise(x, 64, 128) - ref))
    Y = np.abs(np.fft.rfft(ref)).max()
    orders = np.arange(D.size) / R
    for lo, hi in ((0, 0.4 * S), (0.4 * S, 0.49 * S), (0.49 * S, 0.5 * S + 1)):
        sel = (orders >= lo) & (orders < hi)
        print("  overlap 128, orders %5.1f to %5.1f: spectrum of the difference / output's peak %.1e"
              % (lo, min(hi, 0.5 * S), D[sel].max() / Y))


if __name__ == "__main__":
    main()
