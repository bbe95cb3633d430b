#!/usr/bin/env python3
"""Reference vectors for idim's signal module, from SciPy configured to MATLAB's behaviour.
Run once (python3 tools/gen_signal_reference.py); the JSON output is committed and the Rust
tests read it, so the tests never need Python.

MATLAB filtfilt: odd reflection of 3*(nfilt-1) samples at each end (nfilt = max(len(a),
len(b))), initial conditions zi*x(1) from the filter's steady state: this is SciPy's
filtfilt(b, a, x, padtype='odd', padlen=3*(nfilt-1)) with method='pad'.
MATLAB decimate(x, r): cheby1(8, 0.05, 0.8/r), filtfilt as above, then samples
nbeg:r:n (1-based) with nbeg = r - (r*nout - n), nout = ceil(n/r)."""
import json, math
import numpy as np
from scipy import signal

def exact_zi(b, a):
    """The steady state of lfilter for a unit step, z_i = sum_{k>i} (b_k - G a_k) with
    G = sum(b)/sum(a): what lfilter_zi and MATLAB's filtfilt compute by an LU solve of
    (I - A') zi = B, whose condition number reaches 1e10 for cheby1(8, 0.05, 0.08) and
    leaves a relative error of about 3e-9 on zi (1e-8 on the output near the edges)."""
    b = [float(v) / a[0] for v in b]; a = [float(v) / a[0] for v in a]
    n = max(len(a), len(b))
    b += [0.0] * (n - len(b)); a += [0.0] * (n - len(a))
    # Plain left-to-right sums and a right-to-left accumulation, in the order idim uses: the
    # DF2T states of this filter are large and cancel, so even summation order shows at 1e-9.
    sb = 0.0
    for v in b: sb += v
    sa = 0.0
    for v in a: sa += v
    g = sb / sa
    zi = [0.0] * (n - 1)
    acc = 0.0
    for i in range(n - 2, -1, -1):
        acc += b[i + 1] - g * a[i + 1]
        zi[i] = acc
    zi = np.array(zi); b = np.array(b); a = np.array(a)
    A = __import__("scipy").linalg.companion(a).T
    assert np.abs((np.eye(n - 1) - A) @ zi - (b[1:] - a[1:] * b[0])).max() < 1e-12
    return zi

def matlab_filtfilt(b, a, x):
    """MATLAB filtfilt: odd reflection of 3*(nfilt-1), forward and backward lfilter from
    the steady state scaled by the first sample of each pass."""
    nfilt = max(len(a), len(b))
    pad = 3 * (nfilt - 1)
    ext = np.concatenate([2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2:-pad - 2:-1]])
    zi = exact_zi(b, a)
    y, _ = signal.lfilter(b, a, ext, zi=zi * ext[0])
    y, _ = signal.lfilter(b, a, y[::-1], zi=zi * y[-1])
    return y[::-1][pad:-pad]

def stock_filtfilt(b, a, x):
    nfilt = max(len(a), len(b))
    return signal.filtfilt(b, a, x, padtype="odd", padlen=3 * (nfilt - 1))

def matlab_decimate(x, r):
    b, a = signal.cheby1(8, 0.05, 0.8 / r)
    y = matlab_filtfilt(b, a, x)
    n = len(x)
    nout = math.ceil(n / r)
    nbeg = r - (r * nout - n)
    return y[nbeg - 1::r]

rng = np.random.default_rng(42)
n = 3001
t = np.arange(n) * 1e-3
x = np.sin(2 * np.pi * 3 * t) + 0.3 * np.sin(2 * np.pi * 80 * t) + 0.05 * rng.standard_normal(n) + 0.7
out = {"x": x.tolist(), "designs": [], "filtfilt": [], "decimate": [], "stock_filtfilt": []}
for order, wn in [(4, 0.2), (2, 0.05), (6, 0.5), (4, 0.01)]:
    b, a = signal.butter(order, wn)
    out["designs"].append({"kind": "butter", "order": order, "wn": wn, "b": b.tolist(), "a": a.tolist()})
for order, rp, wn in [(8, 0.05, 0.08), (8, 0.05, 0.16), (5, 0.5, 0.3), (4, 1.0, 0.04)]:
    b, a = signal.cheby1(order, rp, wn)
    out["designs"].append({"kind": "cheby1", "order": order, "rp": rp, "wn": wn, "b": b.tolist(), "a": a.tolist()})
for order, wn in [(4, 0.2), (2, 0.05)]:
    b, a = signal.butter(order, wn)
    out["filtfilt"].append({"kind": "butter", "order": order, "wn": wn, "y": matlab_filtfilt(b, a, x).tolist()})
b, a = signal.cheby1(8, 0.05, 0.08)
out["filtfilt"].append({"kind": "cheby1", "order": 8, "rp": 0.05, "wn": 0.08, "y": matlab_filtfilt(b, a, x).tolist()})
for order, rp, wn in [(8, 0.05, 0.08), (8, 0.05, 0.16)]:
    b, a = signal.cheby1(order, rp, wn)
    out["stock_filtfilt"].append({"kind": "cheby1", "order": order, "rp": rp, "wn": wn, "y": stock_filtfilt(b, a, x).tolist()})
for order, wn in [(4, 0.2)]:
    b, a = signal.butter(order, wn)
    out["stock_filtfilt"].append({"kind": "butter", "order": order, "wn": wn, "y": stock_filtfilt(b, a, x).tolist()})
for r, m in [(10, n), (10, n - 7), (5, n - 2), (3, 1000)]:
    out["decimate"].append({"r": r, "n": m, "y": matlab_decimate(x[:m], r).tolist()})
json.dump(out, open("tests/data/signal/reference.json", "w"))
print("wrote tests/data/signal/reference.json")
