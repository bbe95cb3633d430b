"""MJCF out against MuJoCo itself (pip ``mujoco``): an identified model written with
``write_model="....xml"`` compiles in MuJoCo, and its ``mj_inverse`` reproduces the torques idim
identified (to 1e-8 relative), for an MJCF edited in place and for a self-contained MJCF written
from a TOML model. The Rust suite checks the same files by reading them back with idim."""
import pathlib

import mujoco
import numpy as np

import idim

REPO = pathlib.Path(__file__).resolve().parents[2]
IIWA = REPO.parent / "shared" / "data" / "mujoco_iiwa14"


def mujoco_torques(path, q, qd, qdd):
    """``mj_inverse`` with the constraints off: rigid bodies, armature and damping (MuJoCo's
    frictionloss is a constraint, idim's Fc sign(qd) a torque: compared without it)."""
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    out = []
    for a, b, c in zip(q, qd, qdd):
        d.qpos[:], d.qvel[:], d.qacc[:] = a, b, c
        mujoco.mj_inverse(m, d)
        out.append(d.qfrc_inverse.copy())
    return np.array(out)


def states(model, count, seed):
    rng = np.random.default_rng(seed)
    n = model.dof
    return rng.uniform(-1.5, 1.5, (count, n)), rng.normal(0, 1, (count, n)), rng.normal(0, 3, (count, n))


def without_dry_friction(names, chi):
    chi = np.array(chi, dtype=float)
    chi[[i for i, s in enumerate(names) if s.startswith(("Fc", "OFF"))]] = 0.0
    return chi


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def identify_and_write(tmp_path, model, data, settings):
    """IDIM-LS (physically consistent) of `data` on `model`, the model written as MJCF: the
    model, its identified standard parameters without dry friction, and the written file."""
    config = tmp_path / "identify.toml"
    config.write_text(f'model = "{model}"\ndata = "{data}"\n' + settings + 'consistency = "lmi"\n')
    out = tmp_path / "identified.xml"
    result = idim.identify(str(config), write_model=str(out))
    standard = result.to_dict()["consistent"]["standard"]
    m = idim.Model.load(str(model))
    assert m.standard_names == [p["name"] for p in standard]
    return m, without_dry_friction(m.standard_names, [p["value"] for p in standard]), out


def mujoco_against_identified(model, chi, out, seed):
    """MuJoCo's torques on the written file against the identified torques, relative."""
    q, qd, qdd = states(model, 25, seed)
    identified = (model.regressor(q, qd, qdd) @ chi).reshape(q.shape)
    return rel(mujoco_torques(out, q, qd, qdd), identified)


def test_an_identified_mjcf_loads_in_mujoco_and_reproduces_the_identified_torques(tmp_path):
    settings = "[processing]\nhold_midpoint = true\nlowpass_cutoff = 20.0\ndecimate = 50\n[estimation]\ndrive = { OFF = false }\n"
    model, chi, out = identify_and_write(tmp_path, IIWA / "iiwa14.xml", IIWA / "est.csv", settings)
    e = mujoco_against_identified(model, chi, out, 3)
    assert e < 1e-8, e
    # The drive terms went into the joints, near the simulation's truth (armature 0.1 or 0.05,
    # damping 1 or 0.5, frictionloss 1 or 0.5).
    m = mujoco.MjModel.from_xml_path(str(out))
    truth = np.array([1, 1, 1, 1, 0.5, 0.5, 0.5])
    assert np.abs(m.dof_damping / truth - 1).max() < 0.05, m.dof_damping
    assert np.abs(m.dof_frictionloss / truth - 1).max() < 0.05, m.dof_frictionloss


def test_a_toml_model_written_as_mjcf_has_mujocos_torques_equal_to_idims(tmp_path):
    arm = REPO / "tests" / "data" / "pinocchio" / "seed3_dof6"
    settings = '[processing]\nderivatives = "logged"\ndrop_start = 0\ndecimate = 1\n[estimation]\nfriction = "symmetric"\noffset = false\n'
    model, chi, out = identify_and_write(tmp_path, arm / "model.toml", arm / "trajectory.csv", settings)
    e = mujoco_against_identified(model, chi, out, 4)
    assert e < 1e-8, e
    assert idim.Model.load(str(out)).names == model.names
