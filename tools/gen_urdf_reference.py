#!/usr/bin/env python3
"""Reference dynamics of URDF robots from Pinocchio (pip `pin`), for tests/urdf_reference.rs.

For each URDF in tests/data/urdf/, at 9 seeded random states: the inverse dynamics (no
friction), the mass matrix, the nonlinear effects and the joint torque regressor, all in the
order of the movable joints as they appear in the file (the order idim uses), the regressor
columns per joint in Pinocchio's order (m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz, the
inertia about the joint frame's origin, in the URDF child link's axes).

Run once, commit the JSON: python3 tools/gen_urdf_reference.py
"""
import json
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "urdf"


def movable_joints_in_file_order(path):
    tree = ET.parse(path)
    out = []
    for j in tree.getroot().findall("joint"):
        if j.get("type") in ("revolute", "continuous", "prismatic"):
            out.append((j.get("name"), j.get("type")))
    return out


def to_pin_q(model, names_types, q):
    """Joint variables in file order to Pinocchio's configuration (continuous: cos, sin)."""
    qp = pin.neutral(model)
    for (name, kind), v in zip(names_types, q):
        jm = model.joints[model.getJointId(name)]
        if kind == "continuous":
            qp[jm.idx_q] = np.cos(v)
            qp[jm.idx_q + 1] = np.sin(v)
        else:
            qp[jm.idx_q] = v
    return qp


def to_pin_v(model, names_types, v):
    vp = np.zeros(model.nv)
    for (name, _), x in zip(names_types, v):
        vp[model.joints[model.getJointId(name)].idx_v] = x
    return vp


def main():
    for urdf in sorted(ROOT.glob("*.urdf")):
        model = pin.buildModelFromUrdf(str(urdf))
        model.gravity.linear = np.array([0.0, 0.0, -9.81])
        data = model.createData()
        jt = movable_joints_in_file_order(urdf)
        n = len(jt)
        assert model.nv == n, (urdf, model.nv, n)
        idx_v = [model.joints[model.getJointId(name)].idx_v for name, _ in jt]
        rng = np.random.default_rng(7)
        samples = []
        for s in range(9):
            q = rng.uniform(-1.2, 1.2, n)
            for i, (name, kind) in enumerate(jt):
                if kind == "prismatic":
                    q[i] = rng.uniform(-0.08, 0.15)
            v = rng.uniform(-1.5, 1.5, n)
            a = rng.uniform(-3.0, 3.0, n)
            qp, vp, ap = to_pin_q(model, jt, q), to_pin_v(model, jt, v), to_pin_v(model, jt, a)
            tau = pin.rnea(model, data, qp, vp, ap)
            M = pin.crba(model, data, qp)
            M = np.triu(M) + np.triu(M, 1).T
            nle = pin.nonLinearEffects(model, data, qp, vp)
            Y = pin.computeJointTorqueRegressor(model, data, qp, vp, ap)
            # Rows and column blocks in file order.
            rows = [idx_v[i] for i in range(n)]
            cols = []
            for name, _ in jt:
                jid = model.getJointId(name)
                cols.extend(range(10 * (jid - 1), 10 * jid))
            samples.append({
                "q": q.tolist(), "qd": v.tolist(), "qdd": a.tolist(),
                "tau": tau[rows].tolist(),
                "M": M[np.ix_(rows, rows)].tolist(),
                "nle": nle[rows].tolist(),
                "regressor": Y[np.ix_(rows, cols)].tolist(),
            })
        out = {
            "generator": "tools/gen_urdf_reference.py",
            "versions": {"pinocchio": pin.__version__, "numpy": np.__version__},
            "urdf": urdf.name,
            "joints": [name for name, _ in jt],
            "gravity": [0.0, 0.0, -9.81],
            "regressor_columns": "per joint in file order: m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz (about the joint frame origin, URDF child link axes)",
            "samples": samples,
        }
        dst = urdf.with_suffix(".pinocchio.json")
        dst.write_text(json.dumps(out, indent=1) + "\n")
        print(f"{dst.name}: {n} joints, {len(samples)} states")


if __name__ == "__main__":
    main()
