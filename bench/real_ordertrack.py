"""Independent computed order tracking of data.mat's motor current against the pinion
encoder (bench/real_recording.py's reader and edges; scipy splines; a fine angle grid of
65536 points per revolution, so nothing folds; Hann over W = 2 revolutions less the mean,
the DFT at the exact order), against `gearbench ordertrack --json` (docs/real-recordings.md).
usage: real_ordertrack.py data.mat ORDERTRACK.json [MAX_RELATIVE_DIFFERENCE]"""
import sys, json
import numpy as np
sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__)))
import real_recording as rr
from scipy.interpolate import CubicSpline
rec = rr.read(sys.argv[1])
gb = json.load(open(sys.argv[2]))
enc = rec.channels['Dev1_ai8']; cur = rec.channels['Dev1_ai14']
fs = enc['rate']
t_e, thr, _ = rr.edges(enc['data'], fs)
k0 = int(np.argmin(abs(t_e - gb['first_edge_s'])))
print("edge offset to gearbench's first edge: %.3g s" % (t_e[k0] - gb['first_edge_s']))
P, W, M = 1000, 2, 65536
theta = 2 * np.pi * np.arange(len(t_e)) / P
t_of = CubicSpline(theta, t_e)
x = cur['data']; ts = np.arange(len(x)) / fs
xs_of = CubicSpline(ts, x)
out = {}
for w in range(len(gb['channels']['Dev1_ai14']['time_s'])):
    g = theta[k0] + 2 * np.pi * (w + np.arange(W * M) / M)
    y = xs_of(t_of(g))
    y = y - y.mean()
    n = np.arange(W * M); hann = 0.5 - 0.5 * np.cos(2 * np.pi * n / (W * M))
    for k in gb['orders']:
        X = np.sum(hann * y * np.exp(-1j * k * 2 * np.pi * n / M))
        out.setdefault(k, []).append(4 * abs(X) / (W * M))
worst = 0.0
for k in gb['orders']:
    a = np.array(gb['channels']['Dev1_ai14']['amplitude']['%g' % k])
    r = np.array(out[k])
    rel = np.max(abs(a - r) / r)
    worst = max(worst, rel)
    print("order %g: gearbench %s, reference %s, rel %.2e" % (k, np.round(a, 6), np.round(r, 6), rel))
print("worst relative difference %.2e" % worst)
if len(sys.argv) > 3 and not worst <= float(sys.argv[3]):
    sys.exit("real_ordertrack.py: %.2e exceeds %s" % (worst, sys.argv[3]))
