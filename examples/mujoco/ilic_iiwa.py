#!/usr/bin/env python3
"""IDIM-ILIC driving a MuJoCo arm: the KUKA iiwa14 of ../shared/data/mujoco_iiwa14 under torque
control at 1 kHz, encoder noise on the positions the controller reads, and a payload bolted to
the flange mid-run.

The controller starts from the wrong model (iiwa14_prior.urdf: masses and inertias 20 % off,
no friction) and follows the exciting trajectory of excite.toml (10 s period). Every window
(one period) it re-identifies the parameters from the torque it applied and the noise-free
reference, and puts the essential ones into its CTC. MuJoCo is the plant: its armature,
damping and frictionloss are the data set's (README there), its frictionloss MuJoCo's
dry-friction constraint.

    python examples/mujoco/ilic_iiwa.py [--seconds 60] [--payload-at 30] [--payload 2.0]

prints one JSON line: the tracking error per window (rms over the joints of q_r - q, the
plant's true positions), and the gravity torque of the controller's model against MuJoCo's
(`mj_inverse` at rest, the payload included) at 50 poses, at the end and for the prior.
"""
import argparse
import json
import pathlib

import mujoco
import numpy as np

import idim

REPO = pathlib.Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data" / "mujoco_iiwa14"
ARMATURE = [0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05]
DAMPING = [1, 1, 1, 1, 0.5, 0.5, 0.5]
FRICTIONLOSS = [1, 1, 1, 1, 0.5, 0.5, 0.5]
#: The payload: a point mass this far from the flange (link7's frame), along its axis.
PAYLOAD_AT = np.array([0.0, 0.0, 0.1])


def plant():
    """MuJoCo's iiwa14 with the data set's drive terms, 0.5 ms steps, limits off."""
    m = mujoco.MjModel.from_xml_path(str(DATA / "iiwa14.xml"))
    m.dof_armature[:], m.dof_damping[:], m.dof_frictionloss[:] = ARMATURE, DAMPING, FRICTIONLOSS
    m.opt.timestep = 0.0005
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    d = mujoco.MjData(m)
    mujoco.mj_setConst(m, d)
    return m, d


def add_payload(m, d, mass):
    """A point mass at PAYLOAD_AT on link7: its mass, centre of mass and principal inertia."""
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "link7")
    m0, c0 = m.body_mass[b], m.body_ipos[b].copy()
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.body_iquat[b])
    rot = rot.reshape(3, 3)
    total = m0 + mass
    c = (m0 * c0 + mass * PAYLOAD_AT) / total

    def shifted(i_c, mm, p):  # parallel axis, about c
        r = p - c
        return i_c + mm * (r @ r * np.eye(3) - np.outer(r, r))

    inertia = shifted(rot @ np.diag(m.body_inertia[b]) @ rot.T, m0, c0) + shifted(np.zeros((3, 3)), mass, PAYLOAD_AT)
    w, v = np.linalg.eigh(inertia)
    if np.linalg.det(v) < 0:
        v[:, 0] = -v[:, 0]
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, v.flatten())
    m.body_mass[b], m.body_ipos[b], m.body_inertia[b], m.body_iquat[b] = total, c, w, q
    mujoco.mj_setConst(m, d)


def mujoco_gravity(m, poses):
    """The plant's gravity torque g(q) by MuJoCo itself (`mj_inverse` at rest, constraints off)."""
    flags = m.opt.disableflags
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    out = []
    for q in poses:
        d.qpos[:], d.qvel[:], d.qacc[:] = q, 0.0, 0.0
        mujoco.mj_inverse(m, d)
        out.append(d.qfrc_inverse.copy())
    m.opt.disableflags = flags
    return np.concatenate(out)


def gravity_torques(model_path, names, chi, poses):
    """g(q) of the base parameters `chi` (named `names`) on `model_path`'s structure."""
    m = idim.Model.load(model_path)
    bp = m.base_parameters()
    zeros = np.zeros_like(poses)
    w = bp.select(m.regressor(poses, zeros, zeros))
    col = {name: k for k, name in enumerate(bp.names)}
    g = np.zeros(w.shape[0])
    for name, v in zip(names, chi):
        if name in col and not name.startswith(("Fv", "Fc", "OFF")):
            g += w[:, col[name]] * v
    return g


PRIOR = str(DATA / "iiwa14_prior.urdf")


def run(seconds=60.0, payload_at=30.0, payload=2.0, noise=1e-4, seed=1):
    m, d = plant()
    ctrl = idim.ilic_controller(PRIOR, str(DATA / "excite.toml"), rate=1000.0, omega=2 * np.pi * 3, xi=0.707)
    prior_names, prior_chi = ctrl.estimates()
    rng = np.random.default_rng(seed)
    steps, per_window = int(round(seconds * 1000)), 10_000
    errors, windows, added = [], [], False
    sq = np.zeros(7)
    for k in range(steps):
        t = k * 1e-3
        if not added and payload > 0 and t >= payload_at:
            add_payload(m, d, payload)
            added = True
        q_meas = d.qpos + rng.normal(0.0, noise, 7)
        d.ctrl[:] = ctrl.step(t, q_meas)
        if ctrl.update_pending():
            w = ctrl.update()
            windows.append({"k": w["k"], "updated": len(w["updated_names"]), "error": w["error"], "refused": w["refused"]})
        mujoco.mj_step(m, d)
        mujoco.mj_step(m, d)
        qr = reference_position(t + 1e-3)
        sq += (qr - d.qpos) ** 2
        if (k + 1) % per_window == 0:
            errors.append(float(np.sqrt(sq.sum() / per_window / 7)))
            sq[:] = 0
    names, chi = ctrl.estimates()
    poses = np.random.default_rng(7).uniform(-1.5, 1.5, (50, 7))
    g_true = mujoco_gravity(m, poses)
    g_ilic = gravity_torques(PRIOR, names, chi, poses)
    g_prior = gravity_torques(PRIOR, prior_names, prior_chi, poses)
    return {
        "tracking_rms_rad_per_window": errors,
        "windows": windows,
        "gravity_error_rel": float(np.linalg.norm(g_ilic - g_true) / np.linalg.norm(g_true)),
        "gravity_error_rel_prior": float(np.linalg.norm(g_prior - g_true) / np.linalg.norm(g_true)),
    }


_SERIES = {}


def reference_position(t):
    """The reference q_r(t) of excite.toml (its Fourier series, evaluated here)."""
    if not _SERIES:
        import tomllib

        table = tomllib.loads((DATA / "excite.toml").read_text())["trajectory"]
        _SERIES.update(wf=2 * np.pi / table["period"], q0=np.array(table["q0"]), a=np.array(table["a"]), b=np.array(table["b"]))
    wf, q0, a, b = _SERIES["wf"], _SERIES["q0"], _SERIES["a"], _SERIES["b"]
    kw = wf * np.arange(1, a.shape[1] + 1)
    return q0 + (a * np.sin(kw * t) / kw + b * (1 - np.cos(kw * t)) / kw).sum(axis=1)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--payload-at", type=float, default=30.0)
    p.add_argument("--payload", type=float, default=2.0)
    a = p.parse_args()
    print(json.dumps(run(a.seconds, a.payload_at, a.payload)))
