"""Batched regressor on 100 000 TX40 states from Python: idim's batch call against
Pinocchio's Python `computeJointTorqueRegressor` in a loop over the same states (pip `pin`),
same machine, same run. idim's regressor has 14 columns per joint (the 10 inertial ones,
rotor inertia, viscous and Coulomb friction, offset: 84 for the TX40); Pinocchio's has the 10
inertial ones (60): idim computes more columns, the comparison counts them against idim.
A new output array's cost is mostly the kernel zeroing 403 MB of fresh pages; `out=` reuses
one, as a loop over many batches would.

    python python/bench/bench_regressor.py [--states 100000]

The Rust batch without Python is `cargo bench --bench dynamics -- tx40_100k_states`.
"""

import argparse
import os
import time
from pathlib import Path

# NumPy's OpenBLAS keeps a pool of spinning threads that, on a 2-core machine, take CPU from
# idim's batch threads (0.032 s against 0.024 s here). No BLAS is used below, by either side.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import idim  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def best(f, repeat=3):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=100_000)
    a = ap.parse_args()
    n = 6
    rng = np.random.default_rng(0)
    q, qd, qdd = (rng.uniform(-2, 2, (a.states, n)) for _ in range(3))
    m = idim.Model.load("tx40")
    t_all = best(lambda: m.regressor(q, qd, qdd))
    t_one = best(lambda: m.regressor(q, qd, qdd, threads=1))
    print(f"idim batch, every core: {t_all:.4f} s ({1e9 * t_all / a.states:.0f} ns per state)")
    print(f"idim batch, one thread: {t_one:.4f} s ({1e9 * t_one / a.states:.0f} ns per state)")
    # Into a reused buffer, as the Rust batch benchmark writes (no 400 MB allocation per call).
    out = np.empty((a.states * n, 14 * n))
    t_into = best(lambda: m.regressor(q, qd, qdd, out=out))
    t_into1 = best(lambda: m.regressor(q, qd, qdd, out=out, threads=1))
    print(f"idim batch into a reused array, every core: {t_into:.4f} s; one thread: {t_into1:.4f} s")
    try:
        import pinocchio as pin
    except ImportError:
        print("pinocchio (pip pin) not installed: no comparison")
        return
    model = pin.buildModelFromUrdf(str(ROOT / "examples" / "tx40" / "tx40.urdf"))
    data = model.createData()
    # The same states (q maps 1:1 onto the URDF's revolute joints).
    def pin_loop():
        for k in range(a.states):
            pin.computeJointTorqueRegressor(model, data, q[k], qd[k], qdd[k])
    t_pin = best(pin_loop, repeat=1)
    print(f"pinocchio loop: {t_pin:.4f} s ({1e9 * t_pin / a.states:.0f} ns per state)")
    print(f"ratio pinocchio loop / idim batch: {t_pin / t_all:.1f} (every core), {t_pin / t_one:.1f} (one thread)")
    print(f"ratio pinocchio loop / idim batch into a reused array: {t_pin / t_into:.1f} (every core), {t_pin / t_into1:.1f} (one thread)")


if __name__ == "__main__":
    main()
