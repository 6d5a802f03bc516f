#!/usr/bin/env python3
"""Compare two gearbench JSON documents of the same run made with different integrators
(results.json of `validate`, sweep.json of `sweep`, the --json of `contributions`):
every verdict-like field (booleans, strings) must be equal; numbers are reported by how
far they move (the largest relative change per top-level key, and the worst fields).
Strings under keys like "detail" or "message" are printed as text, not judged.
usage: integrator_compare.py A.json B.json [--skip KEY]...   exit 1 when a verdict differs"""
import json
import math
import sys


TEXT_KEYS = ("detail", "message", "error", "integrator", "tool", "file", "note")


def is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def walk(a, b, path, out, scale=0.0):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out["verdicts"].append((path + "." + k, a.get(k, "<absent>"), b.get(k, "<absent>")))
            else:
                walk(a[k], b[k], path + "." + k, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out["verdicts"].append((path, "len %d" % len(a), "len %d" % len(b)))
        # an array's numbers are judged against its largest: an order spectrum's
        # order 0 of a zero-mean TE is rounding, not a metric
        sc = max([abs(v) for v in a + b if is_num(v)] or [0.0])
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, "%s[%d]" % (path, i), out, sc)
    elif isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str) \
            or a is None or b is None:
        if a != b:
            last = path.rsplit(".", 1)[-1]
            out["texts" if any(k in last for k in TEXT_KEYS) else "verdicts"].append((path, a, b))
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        m = max(abs(a), abs(b))
        if a != b and m < 1e-9 * scale:
            out["noise"] += 1
            return
        rel = 0.0 if a == b else abs(a - b) / m
        out["numbers"].append((rel, path, a, b))
    else:
        out["verdicts"].append((path, repr(a), repr(b)))


def validation_metrics(a, b):
    """How far the validation's own metrics move (a results.json of `validate`)."""
    rows = {}

    def upd(k, v):
        rows[k] = max(rows.get(k, 0.0), v)
    for ta, tb in zip(a["tests"], b["tests"]):
        ea, eb = ta["check1"]["te"], tb["check1"]["te"]
        upd("check 1 TE correlation (abs)", abs(ea["correlation"] - eb["correlation"]))
        upd("check 1 TE NRMSE (abs)", abs(ea["nrmse"] - eb["nrmse"]))
        upd("check 1 TE magnitude ratio (rel)", abs(ea["magnitude_ratio"] / eb["magnitude_ratio"] - 1))
        upd("check 1 TE Index_TSA of the model (rel)", abs(ea["index_num_m"] / eb["index_num_m"] - 1))
        upd("check 1 TE shift (deg)", abs(ea["shift_deg"] - eb["shift_deg"]))
        for ch, ca in ta["check1"]["channels"].items():
            cb = tb["check1"]["channels"][ch]
            upd("check 1 channel correlation (abs)", abs(ca["correlation"] - cb["correlation"]))
            upd("check 1 channel NRMSE (abs)", abs(ca["nrmse"] - cb["nrmse"]))
        for ch, ca in ta["check2"].items():
            upd("check 2 model Index_TSA (rel)", abs(ca["index_num"] / tb["check2"][ch]["index_num"] - 1))
    for sa, sb in zip(a["series"], b["series"]):
        for ch, ca in sa["channels"].items():
            cb = sb["channels"][ch]
            upd("series normalised model index (abs)",
                max(abs(x - y) for x, y in zip(ca["num_normalised"], cb["num_normalised"])))
            upd("series max normalised difference (abs)", abs(ca["max_difference"] - cb["max_difference"]))
            upd("series agreement (abs)", abs(ca["agreement"] - cb["agreement"]))
    print("validation metrics, largest change over the tests / series:")
    for k, v in rows.items():
        print("  %-44s %.3g" % (k, v))


def main():
    args = [x for x in sys.argv[1:]]
    skip = []
    while "--skip" in args:
        i = args.index("--skip")
        skip.append(args[i + 1])
        del args[i:i + 2]
    a, b = (json.load(open(p)) for p in args[:2])
    out = {"verdicts": [], "texts": [], "numbers": [], "noise": 0}
    walk(a, b, "", out)
    bad = [v for v in out["verdicts"] if not any(s in v[0] for s in skip)]
    for path, x, y in bad:
        print("DIFFERS %s: %r vs %r" % (path, x, y))
    for path, x, y in out["texts"]:
        print("text %s:\n    %s\n    %s" % (path, x, y))
    nums = sorted(out["numbers"], reverse=True)
    bykey = {}
    for rel, path, x, y in nums:
        top = path.split(".")[1].split("[")[0] if "." in path else path
        bykey[top] = max(bykey.get(top, 0.0), rel)
    print("%d numbers, %d equal, %d below 1e-9 of their array's largest (rounding, not "
          "compared); largest relative change per key:" %
          (len(nums), sum(1 for n in nums if n[0] == 0), out["noise"]))
    for k, v in sorted(bykey.items(), key=lambda kv: -kv[1]):
        print("  %-24s %.3g" % (k, v))
    print("worst fields:")
    for rel, path, x, y in nums[:8]:
        print("  %.3g  %s: %r -> %r" % (rel, path, x, y))
    if isinstance(a, dict) and "tests" in a and "summary" in a:
        validation_metrics(a, b)
        print("summary: %s / %s" % (json.dumps(a["summary"]), json.dumps(b["summary"])))
    print("verdicts: %s" % ("all equal" if not bad else "%d differ" % len(bad)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
