"""IDIM-ILIC driving an external plant: examples/mujoco/ilic_iiwa.py runs MuJoCo's iiwa14 at
1 kHz under the controller built by ``idim.ilic_controller`` (no scenario file) from the wrong
prior, with 1e-4 rad encoder noise and 2 kg added at the flange at 30 s. Tracking must improve
window after window, and after the payload the controller's gravity torque must match MuJoCo's
own (payload included) within 1 %."""
import importlib.util
import pathlib

import numpy as np

import idim

REPO = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("ilic_iiwa", REPO / "examples" / "mujoco" / "ilic_iiwa.py")
example = importlib.util.module_from_spec(spec)
spec.loader.exec_module(example)


def test_ilic_on_mujoco_tracks_better_and_learns_the_payloads_gravity():
    r = example.run(seconds=60.0, payload_at=30.0, payload=2.0)
    e = r["tracking_rms_rad_per_window"]
    assert len(e) == 6 and all(w["error"] is None and w["refused"] is None for w in r["windows"]), r
    assert all(w["updated"] > 0 for w in r["windows"]), r["windows"]
    # The prior's window, then the updated controller's; the payload's window, then after.
    assert e[2] < e[0] / 5, e
    assert e[5] < e[3] / 5, e
    assert r["gravity_error_rel"] < 0.01, r
    assert r["gravity_error_rel_prior"] > 0.1, r


def test_parameters_no_window_updates_keep_the_models_values():
    """The controller starts from the model's parameters, and those it never updates stay
    there (a controller never runs on a zero where the model file gives a value)."""
    data = example.DATA
    ctrl = idim.ilic_controller(example.PRIOR, str(data / "excite.toml"), rate=1000.0, omega=2 * np.pi * 3, xi=0.707, t_obs=2.0, keep_every=0.005)
    names, chi0 = ctrl.estimates()
    assert np.count_nonzero(chi0) > len(chi0) // 2
    m, d = example.plant()
    updated = set()
    for k in range(4000):
        d.ctrl[:] = ctrl.step(k * 1e-3, d.qpos.copy())
        if ctrl.update_pending():
            w = ctrl.update()
            assert w["updated_names"] == [n for n, u in zip(names, w["updated"]) if u]
            updated |= set(w["updated_names"])
        mujoco_step(example, m, d)
    _, chi = ctrl.estimates()
    kept = [i for i, n in enumerate(names) if n not in updated]
    assert kept, "some parameters are not essential in 2 s windows"
    assert all(chi[i] == chi0[i] for i in kept), [(names[i], chi0[i], chi[i]) for i in kept if chi[i] != chi0[i]]


def mujoco_step(example, m, d):
    example.mujoco.mj_step(m, d)
    example.mujoco.mj_step(m, d)
