#!/usr/bin/env python3
"""Reference dynamics of MJCF robots from MuJoCo (pip `mujoco`), for tests/suite/mjcf_reference.rs.

For each arm (the three in tests/data/mjcf/ and the shared iiwa14), at 9 seeded random states:
the joint torque of `mj_inverse` with every constraint disabled (so it holds the rigid bodies,
the armature and the damping, not the frictionloss constraint), the inertia matrix of
`mj_fullM` (armature included), and the model's frictionloss per joint. Joints in MuJoCo's
order, which is the file order idim uses.

Run once, commit the JSON: python3 tools/gen_mjcf_reference.py
"""
import json
import pathlib

import mujoco
import numpy as np

REPO = pathlib.Path(__file__).resolve().parent.parent
ARMS = {
    "panda_style": REPO / "tests/data/mjcf/panda_style.xml",
    "ur_style": REPO / "tests/data/mjcf/ur_style.xml",
    "geom_arm": REPO / "tests/data/mjcf/geom_arm.xml",
    "iiwa14": REPO.parent / "shared/data/mujoco_iiwa14/iiwa14.xml",
}


def states(m, rng, count):
    lo, hi = m.jnt_range[:, 0].copy(), m.jnt_range[:, 1].copy()
    free = ~m.jnt_limited.astype(bool)
    lo[free], hi[free] = -np.pi, np.pi
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.normal(0, 1.0, m.nv), rng.normal(0, 3.0, m.nv)


def reference(name, path, seed):
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    samples = []
    for q, qd, qdd in states(m, rng, 9):
        d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        samples.append({"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": d.qfrc_inverse.tolist(), "M": full.tolist()})
    joints = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    return {
        "source": str(path.relative_to(REPO.parent)),
        "mujoco": mujoco.__version__,
        "joints": joints,
        "frictionloss": m.dof_frictionloss.tolist(),
        "armature": m.dof_armature.tolist(),
        "damping": m.dof_damping.tolist(),
        "samples": samples,
    }


def main():
    out = {name: reference(name, path, seed) for seed, (name, path) in enumerate(ARMS.items(), start=11)}
    target = REPO / "tests/data/mjcf/mujoco_reference.json"
    target.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
