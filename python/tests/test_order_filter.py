"""gb_order_filter (src/dsp/order_filter.c, docs/angle.md "The streamed filter")
against an independent computation: the same design made with scipy (kaiserord for the
length and beta, firwin for the FIR, numpy for the interpolator's windowed sinc),
applied to the whole signal in one block (one FFT convolution), and an independent DFT
of the output against the input's. The C filter gets the signal in pushes of 1000
points, so this is also the blockwise-equals-one-block check."""
import os

import numpy as np
import pytest

cffi = pytest.importorskip("cffi")
signal = pytest.importorskip("scipy.signal")

CDEF = """
typedef struct gb_order_filter gb_order_filter;
typedef int (*gb_order_filter_sink)(void *ctx, const double *const *y, size_t n);
gb_order_filter *gb_order_filter_create(size_t fine_per_rev, size_t samples_per_rev,
                                        size_t n_channels, size_t n_out,
                                        gb_order_filter_sink sink, void *ctx);
size_t gb_order_filter_lead(size_t fine_per_rev, size_t samples_per_rev);
size_t gb_order_filter_half_lengths(const gb_order_filter *f, size_t *fir, size_t *interp);
int gb_order_filter_push(gb_order_filter *f, const double *const *x, size_t n);
int gb_order_filter_finish(gb_order_filter *f);
void gb_order_filter_destroy(gb_order_filter *f);
const char *gb_error_message(void);
"""

ATTEN = 160.0


@pytest.fixture(scope="module")
def lib():
    path = os.environ.get("GEARBENCH_LIBRARY")
    if not path:
        root = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
        path = os.path.join(root, "build", "libgearbench.so")
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    return ffi, ffi.dlopen(path)


def run_c(lib, x_ext, M, S, n_out, push=1000):
    ffi, L = lib
    out = []

    @ffi.callback("int(void *, const double *const *, size_t)")
    def sink(ctx, y, n):
        out.append(np.frombuffer(ffi.buffer(y[0], 8 * n), dtype=np.float64).copy())
        return 0

    f = L.gb_order_filter_create(M, S, 1, n_out, sink, ffi.NULL)
    assert f != ffi.NULL, ffi.string(L.gb_error_message())
    kf, ki = ffi.new("size_t *"), ffi.new("size_t *")
    lead = L.gb_order_filter_half_lengths(f, kf, ki)
    assert lead == L.gb_order_filter_lead(M, S) == kf[0] + ki[0]
    try:
        xs = np.ascontiguousarray(x_ext, dtype=np.float64)
        for a in range(0, xs.size, push):
            part = xs[a:a + push]
            p = ffi.new("const double *[1]", [ffi.cast("const double *", ffi.from_buffer(part))])
            assert L.gb_order_filter_push(f, p, part.size) == 0, ffi.string(L.gb_error_message())
        assert L.gb_order_filter_finish(f) == 0, ffi.string(L.gb_error_message())
    finally:
        L.gb_order_filter_destroy(f)
    return np.concatenate(out), kf[0], ki[0]


def reference(x_ext, M, S, n_out, kf, ki, exact_ends=False):
    """The design from its definition, on the whole signal at once: scipy's firwin
    (Kaiser window, unit DC gain), or with exact_ends the same windowed sinc with the
    window's two end taps 0, as the C kernel has them (|k| = Kf is outside its support)."""
    beta = 0.1102 * (ATTEN - 8.7)
    fc = (S / 2 - 0.5) / M                      # cycles per fine point
    if exact_ends:
        w = signal.windows.kaiser(2 * kf + 1, beta)
        w[0] = w[-1] = 0.0
        h = 2 * fc * np.sinc(2 * fc * np.arange(-kf, kf + 1)) * w
        h /= h.sum()
    else:
        h = signal.firwin(2 * kf + 1, 2 * fc, window=("kaiser", beta))   # unit DC gain
    y = signal.fftconvolve(x_ext, h, mode="valid")   # y[i] at position kf + i
    out = np.empty(n_out)
    k = np.arange(-ki + 1, ki + 1)
    lead = kf + ki
    for j in range(n_out):
        base, r = divmod(j * M, S)
        tau = k - r / S
        w = np.sinc(tau) * np.i0(beta * np.sqrt(np.clip(1 - (tau / ki) ** 2, 0, None))) / np.i0(beta)
        w /= w.sum()
        first = lead + base - ki + 1 - kf
        out[j] = w @ y[first:first + 2 * ki]
    return out


@pytest.mark.parametrize("M,S,R", [(1350, 64, 24), (1280, 1024, 12), (720, 8, 30)])
def test_streamed_filter_is_the_design_on_the_whole_signal(lib, M, S, R):
    ffi, L = lib
    rng = np.random.default_rng(7)
    n_fine, n_out = R * M, R * S
    x = rng.standard_normal(n_fine)            # content at every order up to M/2
    lead = L.gb_order_filter_lead(M, S)
    idx = (np.arange(n_fine + 2 * lead) - lead) % n_fine   # periodic over the R revolutions
    x_ext = x[idx]
    got, kf, ki = run_c(lib, x_ext, M, S, n_out)
    assert got.size == n_out
    # the lengths meet Kaiser's estimate for 160 dB over the two transitions
    ntaps_fir, beta = signal.kaiserord(ATTEN, 2.0 / M)       # one order wide, re Nyquist
    ntaps_int, _ = signal.kaiserord(ATTEN, 2.0 * (1 - S / M))
    assert abs(beta - 0.1102 * (ATTEN - 8.7)) < 1e-12
    assert 2 * kf + 1 >= ntaps_fir and 2 * ki >= ntaps_int - 1
    ref = reference(x_ext, M, S, n_out, kf, ki)
    err = np.max(np.abs(got - ref)) / np.max(np.abs(ref))
    print("M = %d, S = %d: streamed vs one block %.1e of the peak" % (M, S, err))
    # scipy's Kaiser window is not 0 at its two end taps (1 / I0(beta) = 4e-8 of the
    # centre, on taps of 1e-4): 1e-11 here; the rest is rounding
    assert err < 1e-9
    # the same kernel exactly: the blockwise output is the one-block output to rounding
    ref0 = reference(x_ext, M, S, n_out, kf, ki, exact_ends=True)
    err0 = np.max(np.abs(got - ref0)) / np.max(np.abs(ref0))
    print("  with the end taps as the C kernel's: %.1e" % err0)
    assert err0 < 1e-13
    # an independent DFT: every order up to S/2 - 1 is the input's (gain 1 within the
    # ripple), nothing folded in from above S/2 (white noise there as well)
    X = np.fft.rfft(x) / n_fine
    Y = np.fft.rfft(got) / n_out
    orders = np.arange(Y.size) / R
    keep = orders <= S / 2 - 1
    d = np.max(np.abs(Y[keep] - X[:Y.size][keep])) / np.max(np.abs(X))
    print("  spectrum below S/2 - 1 orders: max |Y - X| = %.1e of the largest bin" % d)
    assert d < 1e-6
