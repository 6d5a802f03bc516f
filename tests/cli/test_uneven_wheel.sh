#!/usr/bin/env bash
# An uneven code wheel through the CLI (docs/tach.md, "Uneven code wheels"): the edge
# times of a 100-edge wheel with the real gear encoder's line sizes (4 x 0.48 + 2.06 and
# 1.35 1.48 0.65 1.42 0.68), 5 revolutions of a 50 -> 60 rpm run-up, a glitch and a
# missing pulse next to true edges, written by numpy as an edge-list channel (--edges).
# Expected: refused with the exact counts, repaired to the true edges with every repair
# listed, the uneven lines counted in the JSON, a wrong ppr refused, --tape-correction
# giving the shaft's speed; and a missing pulse that merges two 0.48 lines into one of
# about the mean spacing (the spacing cannot show it) refused, not repaired.
source "$(dirname "$0")/lib.sh"
"$PY" - <<'EOF' || { echo "FAIL: generator"; exit 1; }
import json
import numpy as np
P, REVS = 100, 5
rng = np.random.default_rng(3)
w = 1.0 + 0.01 * rng.standard_normal(P)
w[20:25] = [0.48, 0.47, 0.46, 0.51, 2.06]
w[60:65] = [1.35, 1.48, 0.65, 1.42, 0.68]
w *= P / w.sum()
share = np.concatenate([[0.0], np.cumsum(w)[:-1]]) / P
f0, beta = 50.0 / 60.0, 0.03          # rev/s, rev/s^2
c = 0.3 + np.arange(REVS)[:, None] + share[None, :]
t = (2 * c / (f0 + np.sqrt(f0 * f0 + 2 * beta * c))).ravel()
glitch = t[2 * P + 10] + 0.2 * (t[2 * P + 11] - t[2 * P + 10])   # next to a true edge
missing = t[3 * P + 61]                                          # 1.35 1.48 | 0.65 merged
def write(name, e):
    with open(name, "w") as fp:
        fp.write("# gearbench-recording csv, version 1\n# sample_rate_hz = 1\n# unit edges = s\n")
        fp.write("time_s,edges\n")
        for k, x in enumerate(e):
            fp.write("%d,%.17g\n" % (k, x))
write("wheel.csv", np.sort(np.concatenate([np.delete(t, 3 * P + 61), [glitch]])))
write("hidden.csv", np.delete(t, 3 * P + 21))                     # 0.48 + 0.47 merged
json.dump({"truth": t.tolist(), "glitch": glitch, "missing": missing, "f0": f0, "beta": beta,
           "uneven": int(np.sum(np.abs(w - 1) > 0.35)) * REVS}, open("truth.json", "w"))
EOF
expect 65 "the faults refused with their counts" -- "$G" ias wheel.csv --edges edges --ppr 100
stderr_has "1 missing and 1 extra in all"
expect 0 "repaired" -- "$G" ias wheel.csv --edges edges --ppr 100 --repair-pulses --json
check "the true edges back, each repair listed, the uneven lines counted" '
t = json.load(open("truth.json"))
rep = sorted(d["repairs"], key=lambda r: r["time_s"])
assert [r["kind"] for r in rep] == ["removed", "inserted"], rep
assert rep[0]["time_s"] == t["glitch"], (rep[0], t["glitch"])
assert abs(rep[1]["time_s"] - t["missing"]) < 5e-3 * 0.0104, (rep[1], t["missing"])   # 5e-3 of a spacing
assert d["missing_pulses"] == 1 and d["extra_pulses"] == 1 and d["pulses"] == len(t["truth"]), d
# every uneven line but the two the missing pulse merged (1.35 + 1.48 of revolution 3)
assert d["uneven_lines"] == t["uneven"] - 2, (d["uneven_lines"], t["uneven"])'
expect 65 "a ppr the lines do not repeat at" -- "$G" ias wheel.csv --edges edges --ppr 101 --repair-pulses
stderr_has "comes back 100 edges later, not 101"
stderr_has "or the ppr is wrong"
expect 65 "a missing pulse the spacing does not show: refused" -- "$G" ias hidden.csv --edges edges \
    --ppr 100 --repair-pulses
stderr_has "a pulse is missing or extra there where the spacing does not show it"
expect 0 "with --tape-correction" -- "$G" ias wheel.csv --edges edges --ppr 100 --repair-pulses \
    --tape-correction --json
check "the pulse-interval speed is the shaft's within 3e-3 (1.2 without the correction)" '
t = json.load(open("truth.json"))
tm, rpm = d["time_s"], d["rpm"]
e = max(abs(r / (60 * (t["f0"] + t["beta"] * x)) - 1) for x, r in zip(tm, rpm))
assert e < 3e-3, e'
[ "$failures" -eq 0 ] && echo "all uneven-wheel checks passed" || exit 1
