"""Parameters, simulation and modes from Python against the C CLI's output: the
same recording to the bit, the same modes, the same errors."""
import numpy as np
import pytest

import gearbench as gb


def test_params_defaults_and_overrides():
    p = gb.Params()
    assert p["operation.worm_speed_rpm"] == 1200.0 and p["gearbox.hand"] == "right"
    assert p["gearbox.gear_teeth"] == 30.0
    assert "simulation.duration_s" in p.keys()
    q = gb.Params(overrides={"operation.worm_speed_rpm": 1500, "gearbox.hand": "left"})
    # stored in rad/s, read back in rpm: to rounding
    assert q["operation.worm_speed_rpm"] == pytest.approx(1500.0, rel=1e-15)
    assert q["gearbox.hand"] == "left"
    r = gb.Params(overrides=["friction.mu=0.1"])
    assert r["friction.mu"] == 0.1
    c = q.copy()
    c["friction.mu"] = 0.2
    assert q["friction.mu"] == 0.05 and c["friction.mu"] == 0.2
    assert gb.default_params_path().endswith("worm-gear.ini")


def test_params_errors_carry_the_library_message(tmp_path):
    with pytest.raises(gb.ConfigError) as e:
        gb.Params(overrides={"friction.nu": 1})
    assert e.value.code == gb.GB_ECONFIG and e.value.exit_code == 78
    assert e.value.message.startswith("unknown parameter 'friction.nu'")
    with pytest.raises(gb.ConfigError) as e:
        gb.Params(overrides={"simulation.step_s": 1e-30})
    assert "simulation.step_s" in e.value.message
    with pytest.raises(gb.NoInputError) as e:
        gb.Params(tmp_path / "none.ini")
    assert e.value.code == gb.GB_ENOINPUT and "none.ini" in e.value.message


def test_simulate_gives_the_cli_recording(tmp_path, cli):
    sets = {"simulation.duration_s": 0.05, "operation.gear_torque_Nm": 4}
    rec = gb.simulate(overrides=sets)
    cli("simulate", "--set", "simulation.duration_s=0.05", "--set", "operation.gear_torque_Nm=4",
        "--quiet", "-o", tmp_path / "sim.h5")
    ref = gb.read(tmp_path / "sim.h5")
    assert rec.names == ref.names
    assert rec.names[:6] == ["bearing_worm_x", "bearing_worm_y", "bearing_worm_z",
                             "bearing_gear_x", "bearing_gear_y", "bearing_gear_z"]
    for n in ref.names:
        np.testing.assert_array_equal(rec[n].data, ref[n].data)
        assert (rec[n].unit, rec[n].ppr, rec[n].rate) == (ref[n].unit, ref[n].ppr, ref[n].rate)
    assert len(rec["te"]) == int(0.05 * 25600)
    m, mr = rec.metadata, ref.metadata
    assert m["torque_Nm"] == 4.0 and m["speed_rpm"] == mr["speed_rpm"] == 1200.0


def test_simulate_a_run_up(tmp_path, cli):
    """A speed law through the parameter key operation.speed_profile (docs/model.md
    "Speed and torque laws"): the CLI's --speed-profile recording to the bit, the worm
    angle on the ramp's closed form w0 (settle + t) + a t^2 / 2 (micro-radian vibration)."""
    sets = {"simulation.duration_s": 0.2, "operation.speed_profile": "ramp:1200:2400:0.2"}
    rec = gb.simulate(overrides=sets)
    cli("simulate", "--set", "simulation.duration_s=0.2", "--speed-profile", "ramp:1200:2400:0.2",
        "--quiet", "-o", tmp_path / "ramp.h5")
    ref = gb.read(tmp_path / "ramp.h5")
    for n in ref.names:
        np.testing.assert_array_equal(rec[n].data, ref[n].data)
    m = rec.metadata
    assert m["speed_rpm"] == 1200.0 and m["speed_rpm_end"] == 2400.0
    assert m["speed_profile"] == "ramp:1200:2400:0.2"
    t = np.arange(len(rec["theta_worm"])) / 25600.0
    w0, a = 1200 * np.pi / 30, 1200 * np.pi / 30 / 0.2
    phi = w0 * (m["settle_s"] + t) + a * t * t / 2
    assert np.max(np.abs(rec["theta_worm"].data - phi)) < 1e-4
    with pytest.raises(gb.ConfigError, match="RPM0: speed 0 rpm is outside"):
        gb.simulate(overrides={"operation.speed_profile": "ramp:0:2400:1"})


def test_simulate_progress_and_cancel():
    seen = []
    gb.simulate(overrides={"simulation.duration_s": 0.02}, progress=lambda f: seen.append(f))
    assert seen and seen[-1] <= 1.0 and all(0 <= f <= 1 for f in seen)
    with pytest.raises(gb.CancelledError) as e:
        gb.simulate(overrides={"simulation.duration_s": 0.02}, progress=lambda f: True)
    assert e.value.code == gb.GB_ECANCELLED and e.value.exit_code == 130
    assert e.value.message == "cancelled"

    def boom(f):
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):     # the callback's own exception comes through
        gb.simulate(overrides={"simulation.duration_s": 0.02}, progress=boom)


def test_modes_match_the_cli(cli):
    for sets in ({}, {"damping.beta_s": 1e-5, "operation.gear_torque_Nm": 12}):
        args = []
        for k, v in sets.items():
            args += ["--set", "%s=%r" % (k, v)]
        doc = cli("modes", *args, "--json", as_json=True)
        ms = gb.modes(overrides=sets)
        assert len(ms) == 8 == len(doc["modes"])
        for m, d in zip(ms, doc["modes"]):
            assert m.frequency_hz == d["frequency_hz"] and m.damping_ratio == d["damping_ratio"]
            assert m.dof == d["dof"]
            np.testing.assert_array_equal(m.shape, d["shape"])
        assert [m.frequency_hz for m in ms] == sorted(m.frequency_hz for m in ms)


def test_statics_input_torque_is_the_worm_drive_efficiency():
    import math
    s = gb.statics()
    assert s.q.shape == (8,) and s.mesh_force > 0
    # a worm driving: efficiency (cos phi_n - mu tan lambda) / (cos phi_n + mu cot lambda)
    # with lambda from the radii (the paper's gearbox: 8 N m, Z 1/30, mu 0.05)
    lam = math.atan(1 * 45.2 / (30 * 16.0))
    phi, mu = math.radians(20.0), 0.05
    eff = (math.cos(phi) - mu * math.tan(lam)) / (math.cos(phi) + mu / math.tan(lam))
    assert s.input_torque == pytest.approx(8.0 / 30.0 / eff, rel=1e-3)
