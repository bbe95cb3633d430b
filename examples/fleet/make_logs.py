#!/usr/bin/env python3
"""A sample fleet to run `fleet.py` on: three planar arms simulated under CTC by `idim`, two
days each, the viscous friction of one arm's elbow up 40 % on the second day.

    python examples/fleet/make_logs.py fleet-sample
    python examples/fleet/fleet.py fleet-sample/logs --config fleet-sample/robot.toml

writes `DIR/logs/<robot>/<date>.csv` (t, q, qd, qdd, tau: the reference's derivatives logged)
and the template `DIR/robot.toml`; `fleet.py` then flags r2's `Fv2`, and only it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import idim

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples" / "planar2" / "model.toml"
# robot: (shoulder Fv, elbow Fv) on day 1; r2's elbow drifts.
ROBOTS = {"r1": (0.80, 0.40), "r2": (0.84, 0.38), "r3": (0.78, 0.42)}
DAYS = ("2026-12-14", "2026-12-15")
DRIFT = {"r2": 1.4}


def plant(out: Path, name: str, fv_shoulder: float, fv_elbow: float) -> Path:
    text = MODEL.read_text().replace("Fv = 0.8", f"Fv = {fv_shoulder}", 1).replace("Fv = 0.4", f"Fv = {fv_elbow}", 1)
    p = out / "plants" / f"{name}.toml"
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
    return p


def log(out: Path, robot: str, date: str, model: Path, seed: int) -> Path:
    sc = out / "plants" / f"{robot}-{date}-scenario.toml"
    sc.write_text(
        f'plant = "{model}"\nduration = 10.0\nrate = 1000.0\nsubsteps = 2\nseed = {seed}\n'
        'plant_friction = { kind = "smooth", alpha = 1000.0 }\n'
        '[trajectory]\nkind = "fourier"\nperiod = 10.0\nharmonics = 5\nseed = 3\nfraction = 0.5\n'
        '[controller]\nkind = "ctc"\ninitial = "true"\nedot = "error-difference"\n[sensors]\ntorque_noise = [0.05]\n'
    )
    s = idim.simulate(sc)
    d = out / "logs" / robot
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{date}.csv"
    header = "t,q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2"
    np.savetxt(path, np.hstack([s["t"][:, None], s["qr"], s["qdr"], s["qddr"], s["tau"]]), delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def make_fleet(out: Path) -> Path:
    """Writes the logs and the template under `out`; returns the template's path."""
    for k, (robot, (fs, fe)) in enumerate(ROBOTS.items()):
        for day, date in enumerate(DAYS):
            drift = DRIFT.get(robot, 1.0) if day == 1 else 1.0
            log(out, robot, date, plant(out, f"{robot}-{day}", fs, fe * drift), seed=10 * (day + 1) + k)
    cfg = out / "robot.toml"
    cfg.write_text(f'model = "{MODEL}"\n[processing]\nderivatives = "logged"\ndrop_start = 0\ndecimate = 1\n')
    return cfg


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: make_logs.py DIR")
    print(make_fleet(Path(sys.argv[1])))
