"""A validation campaign from Python: the summary is `gearbench validate --json`'s."""
import json

import pytest

import gearbench as gb


def test_one_test_of_the_shipped_campaign(root, tmp_path, cli):
    campaign = "%s/datasets/campaign/campaign.ini" % root
    v = gb.validate(campaign, tests=["1200rpm_8Nm"], jobs=1)
    doc = cli("validate", campaign, "-o", tmp_path / "out", "--tests", "1200rpm_8Nm", "--json",
              "--no-report", as_json=True)
    assert v.summary["summary"] == doc["summary"]
    assert v.passed is doc["summary"]["pass"] and v.checks == doc["summary"]["checks"] > 0
    assert v.failed == 0
    assert list(v.tests) == ["1200rpm_8Nm"]
    assert v.summary["tests"] == doc["tests"]
    full = v.results()
    assert len(full["tests"][0]["experiment"]["tsa"]) > 0 if "tsa" in full["tests"][0]["experiment"] else True
    # the output folder as `validate -o` writes it
    w = gb.validate(campaign, tests=["1200rpm_8Nm"], output_dir=tmp_path / "py", write_report=False)
    with open(tmp_path / "py" / "results.json") as f:
        assert json.load(f)["summary"] == w.summary["summary"]


def test_validate_errors(root, tmp_path):
    campaign = "%s/datasets/campaign/campaign.ini" % root
    with pytest.raises(gb.NoInputError) as e:
        gb.validate(tmp_path / "nowhere.ini")
    assert e.value.code == gb.GB_ENOINPUT and "nowhere.ini" in e.value.message
    with pytest.raises(gb.NotFoundError) as e:
        gb.validate(campaign, tests=["nope"])
    assert e.value.code == gb.GB_ENOTFOUND and "nope" in e.value.message
    with pytest.raises(gb.ConfigError) as e:
        gb.validate(campaign, sets=["friction.nu=1"])
    assert e.value.code == gb.GB_ECONFIG
