"""Recordings from Python: numpy in and out, every format the library writes read
back to the bit, a file the C CLI wrote read to the same samples as h5py reads,
zero-copy views that outlive their Recording object, read options, and the
library's errors with their exact codes and messages."""
import gc
import re

import h5py
import numpy as np
import pytest

import gearbench as gb


def sample_recording():
    rng = np.random.default_rng(7)
    x = rng.standard_normal(1000)
    y = np.sin(np.arange(1000) * 0.01)
    rec = gb.Recording.from_arrays({"acc": x, "tach": y}, 25600.0, units={"acc": "m/s2", "tach": "V"},
                                   ppr={"tach": 25}, metadata={"speed_rpm": 1200, "rig": "bench A"})
    return rec, x, y


def test_from_arrays_copies_and_views():
    rec, x, y = sample_recording()
    assert rec.names == ["acc", "tach"] and len(rec) == 2 and "acc" in rec and "nope" not in rec
    ch = rec["acc"]
    assert (ch.name, ch.unit, ch.rate, ch.ppr, len(ch)) == ("acc", "m/s2", 25600.0, 0, 1000)
    assert rec["tach"].ppr == 25 and rec[1].name == "tach" and rec[-1].name == "tach"
    np.testing.assert_array_equal(ch.data, x)
    x[0] = 99.0                      # the recording holds its own copy
    assert ch.data[0] != 99.0
    assert not ch.data.flags.writeable
    with pytest.raises(ValueError):
        ch.data[0] = 1.0
    assert rec.metadata == {"speed_rpm": 1200.0, "rig": "bench A"}
    assert rec.format == "auto"
    np.testing.assert_array_equal(ch.time[:3], np.arange(3) / 25600.0)


def test_view_keeps_the_recording_alive():
    rec, x, _ = sample_recording()
    data = rec["acc"].data
    ptr = data.__array_interface__["data"][0]
    del rec
    gc.collect()
    for _ in range(50):             # churn the allocator: a freed buffer would be reused
        gb.Recording.from_arrays({"z": np.zeros(1000)}, 1.0)
    assert data.__array_interface__["data"][0] == ptr   # still the library's memory, no copy
    np.testing.assert_array_equal(data, x)


@pytest.mark.parametrize("ext,kw", [(".h5", {}), (".csv", {}), (".mat", {}), (".tdms", {}),
                                    (".uff", {"uff_binary": True}), (".h5", {"deflate_level": 0}),
                                    (".uff", {})])
def test_write_read_round_trip(tmp_path, ext, kw):
    rec, x, y = sample_recording()
    path = tmp_path / ("r" + ext)
    rec.write(path, **kw)
    back = gb.read(path)
    assert back.names == ["acc", "tach"]
    # every format is exact but ASCII UFF58: 13 significant digits, half a unit of the
    # 13th is at most 5e-13 of the value
    rtol = 5.01e-13 if ext == ".uff" and not kw else 0.0
    np.testing.assert_allclose(back["acc"].data, x, rtol=rtol, atol=0)
    np.testing.assert_allclose(back["tach"].data, y, rtol=rtol, atol=0)
    assert back["acc"].rate == 25600.0
    assert back["acc"].unit == "m/s2"


def test_hdf5_float32_and_metadata(tmp_path):
    rec, x, _ = sample_recording()
    rec.write(tmp_path / "f.h5", float32=True)
    back = gb.read(tmp_path / "f.h5")
    np.testing.assert_array_equal(back["acc"].data, x.astype(np.float32).astype(np.float64))
    assert back.metadata["rig"] == "bench A" and back.metadata["speed_rpm"] == 1200.0
    assert back["tach"].ppr == 25 and back.format == "hdf5"


def test_reads_what_the_cli_wrote_as_h5py_does(tmp_path, cli):
    out = tmp_path / "sim.h5"
    cli("simulate", "--duration", "0.05", "--quiet", "-o", out)
    rec = gb.read(out)
    with h5py.File(out, "r") as f:
        names = list(f["channels"])
        assert sorted(rec.names) == sorted(names) and len(names) == 13
        for n in names:
            np.testing.assert_array_equal(rec[n].data, f["channels"][n][()])
            assert rec[n].rate == f["channels"][n].attrs["sample_rate"]
    assert rec["tach_worm"].ppr == 25 and rec["tach_gear"].ppr == 215
    assert rec.metadata["speed_rpm"] == 1200.0


def test_read_options(tmp_path):
    rec, x, y = sample_recording()
    rec.write(tmp_path / "r.h5")
    only = gb.read(tmp_path / "r.h5", channels=["tach"], units={"tach": "volt"})
    assert only.names == ["tach"] and only["tach"].unit == "volt"
    # a WAV with channel names given here (no sidecar) and a CSV with its format named
    import scipy.io.wavfile
    scipy.io.wavfile.write(tmp_path / "a.wav", 8000, np.stack([x, y], axis=1).astype(np.float32) / 10)
    w = gb.read(tmp_path / "a.wav", names=["left", "right"])
    assert w.names == ["left", "right"] and w["left"].rate == 8000.0
    np.testing.assert_array_equal(w["right"].data, (y.astype(np.float32) / np.float32(10)).astype(np.float64))
    rec.write(tmp_path / "r.csv")
    assert gb.read(tmp_path / "r.csv", format="csv").format == "csv"


def test_missing_file_is_no_input_with_the_library_message(tmp_path):
    path = tmp_path / "nope.h5"
    with pytest.raises(gb.NoInputError) as e:
        gb.read(path)
    assert e.value.code == gb.GB_ENOINPUT == -4
    assert e.value.name == "GB_ENOINPUT" and e.value.exit_code == 66
    assert str(e.value) == "cannot open '%s': No such file or directory" % path
    assert isinstance(e.value, gb.Error)


def test_errors_carry_code_and_message(tmp_path):
    rec, _, _ = sample_recording()
    with pytest.raises(gb.NotFoundError) as e:
        rec["nope"]
    assert e.value.code == gb.GB_ENOTFOUND and "nope" in str(e.value)
    assert isinstance(e.value, LookupError)
    with pytest.raises(gb.InvalidError) as e:
        rec.add("acc", np.zeros(3), 100.0)          # a repeated name: the library refuses
    assert e.value.code == gb.GB_EINVAL and "acc" in str(e.value)
    with pytest.raises(gb.InvalidError):
        rec.add("two_d", np.zeros((2, 2)), 100.0)   # refused before the library is called
    with pytest.raises(gb.InvalidError) as e:
        gb.read(tmp_path / "x.h5", format="xls")
    (tmp_path / "junk.h5").write_bytes(b"\x00" * 100)
    with pytest.raises(gb.NoInputError) as e:
        gb.read(tmp_path / "junk.h5")
    assert e.value.code == -4
    with pytest.raises(gb.NotFoundError):
        rec.write(tmp_path / "r.h5")
        gb.read(tmp_path / "r.h5", channels=["absent"])
    with pytest.raises(gb.CantCreateError) as e:
        rec.write(tmp_path / "no" / "such" / "dir" / "r.h5")
    assert e.value.code == gb.GB_ECANTCREAT and e.value.exit_code == 73


def test_every_library_code_has_its_exception():
    import headers
    text = headers.all_headers()
    enum = headers.typedef(text, "gb_status")
    codes = dict((n, int(v)) for n, v in re.findall(r"(GB_\w+)\s*=\s*(-?\d+)", enum))
    assert codes == gb.CODES
    for name, code in codes.items():
        if code == 0:
            continue
        cls = gb._lib.ERRORS[code]
        e = cls("m")
        assert e.code == code and e.name == name and isinstance(e, gb.Error)
        assert e.exit_code == gb.lib.gb_exit_code(code)
        assert gb._lib.error(code).__class__ is cls
