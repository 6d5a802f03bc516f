"""Validation campaigns (include/gearbench/validate.h, docs/validate.md): a campaign
file's bench recordings and their simulations through the same chain, checks 1 and
2, the findings."""
import json
import os

from ._lib import ffi, lib, libc, jansson, check, check_ptr, cstr_array, error, CODES

ECHECK = CODES["GB_ECHECK"]


class Validation:
    """A finished run: passed (bool), checks (judged metrics), failed (how many
    failed), summary (results.json without the arrays, as `gearbench validate --json`
    prints it) and results() (the whole results.json as a dict)."""

    def __init__(self, handle, campaign):
        self._campaign = campaign   # the validation borrows it
        self._h = ffi.gc(handle, lib.gb_validation_destroy)
        self.summary = self._json(False)
        s = self.summary.get("summary", {})
        self.passed = bool(s.get("pass"))
        self.checks = s.get("checks")
        self.failed = s.get("failed")
        self.tests = {t["name"]: t for t in self.summary.get("tests", [])}

    def _json(self, full):
        doc = lib.gb_validation_json(self._h, 1 if full else 0, ffi.NULL)
        if doc == ffi.NULL:
            raise error(-1)
        try:
            text = jansson.json_dumps(doc, 0)
            try:
                return json.loads(ffi.string(text).decode("utf-8"))
            finally:
                libc.free(text)
        finally:
            jansson.json_delete(doc)

    def results(self):
        return self._json(True)

    def __repr__(self):
        return "Validation(%s, %s checks, %s failed)" % ("pass" if self.passed else "FAIL",
                                                        self.checks, self.failed)


class _Campaign:
    def __init__(self, path, sets, tests):
        self._h = ffi.gc(check_ptr(lib.gb_campaign_load(os.fspath(path).encode())), lib.gb_campaign_destroy)
        for s in (sets.items() if isinstance(sets, dict) else sets or ()):
            a = "%s=%s" % s if isinstance(s, tuple) else s
            check(lib.gb_campaign_set(self._h, a.encode()))
        if tests is not None:
            if isinstance(tests, str):
                tests = [tests]
            arr, keep = cstr_array(list(tests))
            check(lib.gb_campaign_select(self._h, ffi.cast("const char *const *", arr), len(tests)))


def validate(campaign, sets=None, tests=None, jobs=0, output_dir=None, write_report=True):
    """Run a validation campaign file: a Validation. sets: model overrides (dict or
    "section.key=value" list, gb_campaign_set); tests: names to run (default all);
    jobs: threads (0: all cores). With output_dir the outputs (results.json, CSV
    tables, report.html unless write_report is False) are written there as
    `gearbench validate -o` does; a failed check is not an exception: see .passed."""
    c = _Campaign(campaign, sets, tests)
    o = ffi.new("gb_validate_options *")
    lib.gb_validate_options_init(o)
    o.jobs = int(jobs)
    o.write_report = 1 if write_report else 0
    if output_dir is None:
        h = lib.gb_validate_run(c._h, o)
        return Validation(check_ptr(h), c)
    out = ffi.new("gb_validation **")
    rc = lib.gb_validate_to_dir(c._h, os.fspath(output_dir).encode(), o, out)
    if rc != 0 and rc != ECHECK:
        raise error(rc)
    return Validation(out[0], c)
