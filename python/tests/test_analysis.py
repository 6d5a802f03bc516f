"""The angle domain from Python against known answers: a synthesised tach at a
known speed law gives that IAS, a known order signal its TSA and order amplitudes,
two synthesised encoders with a known transmission error that TE; and the same
numbers as the C CLI on the same file."""
import math

import numpy as np
import pytest

import gearbench as gb

FS = 25600.0
THETA_RATE = 5000.0


def theta_worm(t, rpm=1200.0, eps=0.02, ff=1.3):
    """The worm angle of bench/bench_chain.c: a 2 % speed fluctuation at 1.3 Hz."""
    f0 = rpm / 60.0
    return 2 * np.pi * f0 * (t + eps / (2 * np.pi * ff) * np.sin(2 * np.pi * ff * t))


def pulses(theta_fn, seconds, ppr, **kw):
    t = np.arange(int(seconds * THETA_RATE) + 16) / THETA_RATE
    return gb.synthesize_pulses(theta_fn(t), THETA_RATE, int(seconds * FS), FS, ppr, **kw)


def test_ias_of_a_steady_tach():
    x, edges = pulses(lambda t: theta_worm(t, eps=0.0), 2.0, 25)
    r = gb.ias(x, rate=FS, ppr=25)
    # edge timing within ~1e-5 sample rms of the windowed-sinc detector (docs/tach.md):
    # over an interval of 51.2 samples that is ~3e-7 of the speed; 2e-6 leaves room
    np.testing.assert_allclose(r.rpm, 1200.0, rtol=2e-6)
    assert abs(r.mean_rpm - 1200.0) < 1e-3
    assert len(r.time) == len(r.tach.edge_times) - 1 and r.tach.ppr == 25


def test_ias_follows_a_speed_law_against_the_exact_edges():
    x, edges = pulses(theta_worm, 3.0, 25)
    rec = gb.Recording.from_arrays({"tach_worm": x}, FS, ppr={"tach_worm": 25})
    r = gb.ias(rec)                                  # ppr from the channel's attribute
    t = r.tach.edge_times
    # every detected edge is one of the exact ones (edges near the ends are not reported)
    k = np.searchsorted(edges, t[0] - 1e-6)
    truth = edges[k:k + len(t)]
    # within 2e-4 sample of the exact edges (the detector's ~5e-6 sample rms, docs/tach.md,
    # with the worst edges of a changing speed)
    np.testing.assert_allclose(t, truth, rtol=0, atol=2e-4 / FS)
    rpm_true = 60.0 / (25 * np.diff(truth))
    np.testing.assert_allclose(r.rpm, rpm_true, rtol=2e-6)
    np.testing.assert_allclose(r.time, 0.5 * (truth[1:] + truth[:-1]), rtol=0, atol=2e-4 / FS)


def test_tsa_compute_and_order_spectrum_closed_form():
    S, R = 256, 12
    j = np.arange(S * R)
    th = 2 * np.pi * j / S
    y = 0.5 + 2.0 * np.cos(3 * th + 0.4) + 0.25 * np.sin(7 * th)
    tsa = gb.tsa_compute(y, S)
    np.testing.assert_allclose(tsa, y[:S], atol=1e-12)
    amp, ph = gb.order_spectrum(tsa)
    assert len(amp) == S // 2
    assert abs(amp[0] - 0.5) < 1e-12 and abs(amp[3] - 2.0) < 1e-12 and abs(amp[7] - 0.25) < 1e-12
    assert abs(ph[3] - 0.4) < 1e-12 and abs(ph[7] + np.pi / 2) < 1e-12
    others = np.delete(amp, [0, 3, 7])
    assert others.max() < 1e-12
    with pytest.raises(gb.InvalidError):
        gb.tsa_compute(y[:-1], S)
    with pytest.raises(gb.DataError) as e:
        gb.order_spectrum(np.full(S, np.nan))
    assert e.value.code == gb.GB_EDATA


def known_order_recording(seconds=4.0):
    x, _ = pulses(theta_worm, seconds, 25)
    n = len(x)
    t = np.arange(n) / FS
    w = theta_worm(t)
    acc = 1.5 * np.cos(w + 0.3) + 0.4 * np.cos(3 * w - 1.0)
    line = 0.2 * np.cos(2 * np.pi * 50 * t)      # not synchronous: order 2.5 at 1200 rpm
    return gb.Recording.from_arrays({"tach_worm": x, "acc": acc, "line": line}, FS,
                                    units={"acc": "m/s2", "line": "m/s2"}, ppr={"tach_worm": 25}), acc


def test_chain_tsa_of_a_known_order_signal(tmp_path):
    rec, _ = known_order_recording()
    res = gb.chain(rec, "tach_worm", samples_per_rev=512)
    assert list(res.channels) == ["acc", "line"] and res.samples_per_rev == 512
    c = res["acc"]
    assert c.unit == "m/s2" and len(c.tsa) == 512 and len(c.orders) == 256
    # order amplitudes of a TSA within 1e-5 (docs/angle.md) under the 2 % fluctuation
    assert abs(c.orders[1] - 1.5) < 1e-5 * 1.5
    assert abs(c.orders[3] - 0.4) < 1e-5 * 1.5
    assert np.delete(c.orders, [1, 3]).max() < 1e-5 * 1.5
    assert abs(c.index - c.orders[1]) == 0
    # the line is not synchronous: what is left of it after R revolutions is of the
    # order of its amplitude / R (its phase drifts by half a cycle per revolution)
    assert res["line"].orders.max() < 0.2 * 2 / res.revolutions
    # the TSA is the signal on the tach's angle grid: A cos(theta + phase) with the
    # order's own phase from the spectrum
    amp, ph = gb.order_spectrum(c.tsa)
    grid = 2 * np.pi * np.arange(512) / 512
    model = amp[1] * np.cos(grid + ph[1]) + amp[3] * np.cos(3 * grid + ph[3])
    assert np.abs(c.tsa - model).max() < 1e-5 * 1.9
    assert abs(res.mean_rpm - 1200) < 1200 * 0.021
    assert res.t_query is not None and len(res.t_query) == res.revolutions * 512
    # the same chain from the file, and the one-channel helpers
    rec.write(tmp_path / "k.h5")
    f = gb.chain(tmp_path / "k.h5", samples_per_rev=512)
    np.testing.assert_array_equal(f["acc"].tsa, c.tsa)
    np.testing.assert_array_equal(gb.tsa(rec, "acc", samples_per_rev=512), c.tsa)
    np.testing.assert_array_equal(gb.orders(tmp_path / "k.h5", "acc", samples_per_rev=512), c.orders)
    # one thread and two: the same bits (gb_chain_options.jobs)
    for jobs in (1, 2):
        j = gb.chain(tmp_path / "k.h5", samples_per_rev=512, jobs=jobs)
        for name in ("acc", "line"):
            assert j[name].tsa.tobytes() == f[name].tsa.tobytes()
            assert j[name].orders.tobytes() == f[name].orders.tobytes()


def test_chain_matches_the_cli(tmp_path, cli):
    rec, _ = known_order_recording(3.0)
    rec.write(tmp_path / "k.h5")
    doc = cli("tsa", tmp_path / "k.h5", "--tach", "tach_worm", "--json", as_json=True)
    res = gb.chain(tmp_path / "k.h5", "tach_worm")
    assert doc["revolutions"] == res.revolutions and doc["samples_per_rev"] == 1024
    np.testing.assert_array_equal(np.array(doc["channels"]["acc"]["tsa"]), res["acc"].tsa)
    np.testing.assert_array_equal(np.array(doc["channels"]["acc"]["orders"]), res["acc"].orders)


def test_chain_errors():
    rec, _ = known_order_recording(3.0)
    with pytest.raises(gb.NotFoundError) as e:
        gb.chain(rec, "tach_nope")
    assert e.value.code == gb.GB_ENOTFOUND and "tach_nope" in e.value.message
    with pytest.raises(gb.InvalidError) as e:
        gb.chain(rec, samples_per_rev=513)
    assert e.value.code == gb.GB_EINVAL
    with pytest.raises(gb.DataError) as e:       # the 2 % fluctuation over a 1 % limit
        gb.chain(rec, max_speed_variation=0.01)
    assert "max-speed-variation" in e.value.message or "speed" in e.value.message


# ---- transmission error -------------------------------------------------------------
PHI_N = math.radians(20.0)
RW, RG, ZW, ZG = 0.016, 0.0452, 1, 30
LAMBDA = math.atan(ZW * RG / (ZG * RW))
C2 = math.cos(PHI_N) * math.cos(LAMBDA)
TE1, TE2 = 2e-6, 0.5e-6      # m at worm orders 1 and 2


def te_true(theta_w):
    return TE1 * np.cos(theta_w) + TE2 * np.sin(2 * theta_w)


def two_encoders(seconds=3.2, rpm=1200.0):
    """Worm and gear tachs (25 / 215 ppr) of shafts whose TE is te_true (paper
    Eq. 22: te = C2 R_g (theta_w Z_w / Z_g - theta_g))."""
    th_w = lambda t: 2 * np.pi * rpm / 60.0 * t
    th_g = lambda t: th_w(t) * ZW / ZG - te_true(th_w(t)) / (C2 * RG)
    xw, _ = pulses(th_w, seconds, 25)
    xg, _ = pulses(th_g, seconds, 215)
    return gb.Recording.from_arrays({"tach_worm": xw, "tach_gear": xg}, FS,
                                    ppr={"tach_worm": 25, "tach_gear": 215})


def test_te_of_two_synthesised_encoders(tmp_path, cli):
    rec = two_encoders()
    r = gb.te(rec, samples_per_rev=512)
    assert r.mesh_order == 1 and r.samples_per_rev == 512 and r.worm_tape == "uncorrected"
    assert abs(r.speed_ratio - 30.0) < 1e-6 * 30
    assert abs(r.lead_angle_deg - math.degrees(LAMBDA)) < 1e-12
    # the gear angle comes from a cubic spline through its edges, 7.2 per period of
    # the order-1 TE: the spline's error bound 5/384 (omega h)^4 is 7.7e-3 of it
    assert abs(r.orders[1] - TE1) < 7.7e-3 * TE1
    assert abs(r.orders[2] - TE2) < 7.7e-3 * 16 * TE2 + 7.7e-3 * TE1
    assert abs(r.index - r.orders[1]) == 0
    # the TSA against the TE on the worm's grid angle (stripe 0 at 0)
    # (the tach's angle 0 is its first edge: the shaft angle there is added)
    grid = r.theta_start + 2 * np.pi * np.arange(512) / 512 + 2 * np.pi * 20.0 * r.worm.edge_times[0]
    assert np.abs(r.te_tsa - te_true(grid)).max() < 7.7e-3 * (TE1 + 16 * TE2)
    # the CLI on the same file gives the same numbers
    rec.write(tmp_path / "te.h5")
    doc = cli("te", tmp_path / "te.h5", "--worm-tach", "tach_worm", "--gear-tach", "tach_gear",
              "--samples-per-rev", "512", "--json", as_json=True)
    assert doc["revolutions"] == r.revolutions and doc["mesh_order"] == 1
    np.testing.assert_allclose(np.array(doc["te_tsa"]), r.te_tsa, rtol=0, atol=1e-15 * TE1)
    np.testing.assert_allclose(np.array(doc["orders"]), r.orders, rtol=0, atol=1e-15 * TE1)
    assert doc["first_edge_s"] == r.first_edge_s and doc["last_edge_s"] == r.last_edge_s
    # from the file, with a span
    s = gb.te(tmp_path / "te.h5", samples_per_rev=512, from_s=1.0, to_s=2.0)
    assert s.first_edge_s >= 1.0 and s.last_edge_s <= 2.0 and s.revolutions == 19


def test_te_refuses_swapped_tachs():
    rec = two_encoders()
    with pytest.raises(gb.DataError) as e:
        gb.te(rec, worm_tach="tach_gear", gear_tach="tach_worm", worm_ppr=215, gear_ppr=25)
    assert e.value.code == gb.GB_EDATA and "swapped" in e.value.message
    with pytest.raises(gb.InvalidError):
        gb.te(rec, worm_tach="tach_worm", gear_tach="tach_worm")
    with pytest.raises(gb.InvalidError) as e:          # S odd: gb_te_run refuses it
        gb.te(rec, samples_per_rev=513)
    assert e.value.code == gb.GB_EINVAL and e.value.message


def test_te_of_the_shipped_bench_recording_matches_the_cli(root, cli):
    bench = "%s/datasets/campaign/bench/1200rpm_8Nm.h5" % root
    cal = "%s/datasets/campaign/calibration.h5" % root
    doc = cli("te", bench, "--worm-tach", "tach_worm", "--gear-tach", "tach_gear",
              "--tape-calibration", cal, "--gear-tape-calibration", cal, "--repair-pulses", "--json",
              as_json=True)
    r = gb.te(bench, tape_calibration=cal, gear_tape_calibration=cal, repair=True)
    np.testing.assert_array_equal(r.te_tsa, doc["te_tsa"])
    np.testing.assert_array_equal(r.orders, doc["orders"])
    for k in ("revolutions", "mean_rpm", "gear_mean_rpm", "speed_ratio", "lead_angle_deg",
              "first_edge_s", "last_edge_s", "worm_tape", "gear_tape", "missing_pulses",
              "extra_pulses", "mesh_order", "index", "sign_convention", "warnings"):
        assert getattr(r, k) == doc[k], k
    assert r.te_tsa.base is not None and not r.te_tsa.flags.writeable   # a view of the result


def test_tach_from_edges_and_angle():
    x, edges = pulses(lambda t: theta_worm(t, eps=0.0), 1.0, 25)
    t = gb.Tach.from_edges(edges, 25)
    assert abs(t.mean_rpm - 1200.0) < 1e-6
    np.testing.assert_allclose(t.edge_angles, 2 * np.pi / 25 * np.arange(len(edges)), atol=1e-9)
    ang = theta_worm(np.arange(25600) / FS, eps=0.0)
    a = gb.Tach.from_angle(ang, FS, ppr=64)
    assert abs(a.mean_rpm - 1200.0) < 1e-6 and a.ppr == 64
    with pytest.raises(gb.DataError) as e:
        gb.Tach.from_edges(edges[::-1], 25)
    assert e.value.code == gb.GB_EDATA
    with pytest.raises(gb.DataError) as e:
        gb.Tach(np.zeros(1000), FS, 25)
    assert e.value.code == gb.GB_EDATA and e.value.message

