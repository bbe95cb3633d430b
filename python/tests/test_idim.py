"""The Python package against independent references (Pinocchio's vectors committed in
tests/data/pinocchio), against the Rust results (the EMPS digits of `idim identify`), batched
against one state at a time, and its refusals of bad arrays."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import idim

ROOT = Path(__file__).resolve().parents[2]
PIN = ROOT / "tests" / "data" / "pinocchio"


def samples(name):
    return json.loads((PIN / name / "checks.json").read_text())["samples"]


@pytest.mark.parametrize("arm", ["seed1_dof6", "seed2_dof3"])
def test_kernels_match_pinocchio(arm):
    m = idim.Model.load(str(PIN / arm / "model.toml"))
    n = m.dof
    for s in samples(arm):
        q, qd, qdd = (np.array(s[k]) for k in ("q", "qd", "qdd"))
        tau = np.array(s["tau_rnea"])
        assert np.allclose(m.rnea(q, qd, qdd), tau, rtol=0, atol=1e-10 * max(1.0, abs(tau).max()))
        assert np.allclose(m.mass_matrix(q), np.array(s["M"]), rtol=0, atol=1e-10)
        assert np.allclose(m.forward_dynamics(q, qd, tau), qdd, rtol=0, atol=1e-8)
        w = m.regressor(q, qd, qdd)
        y = np.array(s["Y_khalil_order"])
        inertial = np.concatenate([w[:, 14 * j : 14 * j + 10] for j in range(n)], axis=1)
        assert np.allclose(inertial, y, rtol=0, atol=1e-10 * max(1.0, abs(y).max()))
        assert np.allclose(w @ m.standard_parameters(), m.rnea(q, qd, qdd), atol=1e-10)


def test_batches_equal_one_state_at_a_time():
    m = idim.Model.load("tx40")
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.uniform(-2, 2, (50, 6)) for _ in range(3))
    tau = m.rnea(q, qd, qdd)
    w = m.regressor(q, qd, qdd, threads=2)
    mm = m.mass_matrix(q)
    acc = m.forward_dynamics(q, qd, tau)
    for k in range(50):
        assert np.array_equal(tau[k], m.rnea(q[k], qd[k], qdd[k]))
        assert np.array_equal(w[6 * k : 6 * k + 6], m.regressor(q[k], qd[k], qdd[k]))
        assert np.array_equal(mm[k], m.mass_matrix(q[k]))
        assert np.array_equal(acc[k], m.forward_dynamics(q[k], qd[k], tau[k]))
    assert np.allclose(acc, qdd, atol=1e-9)
    out = np.empty_like(w)
    assert m.regressor(q, qd, qdd, out=out) is out and np.array_equal(out, w)
    with pytest.raises(ValueError, match="out"):
        m.regressor(q, qd, qdd, out=np.empty((3, 84)))
    smooth = m.rnea(q, qd, qdd, coulomb="smooth", alpha=50.0)
    assert not np.array_equal(smooth, tau)


def test_base_parameters():
    m = idim.Model.load("tx40")
    b = m.base_parameters()
    assert b.rank == 58 and len(b.names) == 58 and b.names[0] == "ZZ1R"
    assert b.expressions[0].startswith("ZZ1R = ZZ1 + Ia1 + YY2")
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-1, 1, (5, 6)) for _ in range(3))
    wb = b.select(m.regressor(q, qd, qdd))
    assert wb.shape == (30, 58)
    assert np.allclose(wb @ b.values, m.rnea(q, qd, qdd).reshape(-1), atol=1e-10)
    assert np.allclose(b.base_values(m.standard_parameters()), b.values)


def test_identify_reproduces_the_emps_digits():
    r = idim.identify(ROOT / "examples" / "emps" / "identify.toml")
    assert r.names == ["M1R", "Fv1", "Fc1", "OFF1"]
    for name, v in [("M1R", 95.1089), ("Fv1", 203.5034), ("Fc1", 20.3935), ("OFF1", -3.1648)]:
        assert round(r[name], 4) == v
    assert round(r.relative_error_pct, 4) == 4.0834
    d = r.to_dict()
    for k in ["parameters", "relative_error_pct", "condition_number", "per_joint", "warnings", "validation", "settings"]:
        assert k in d
    assert d["parameters"][0]["std_pct"] == pytest.approx(r.percent_std[0])
    pd = pytest.importorskip("pandas")
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and df.loc["M1R", "value"] == pytest.approx(95.10893, abs=1e-4)


def test_simulate_then_identify_arrays_recovers_the_plant():
    log = idim.simulate(ROOT / "examples" / "planar2" / "scenario.toml")
    n = 2
    assert log["t"].ndim == 1 and log["q"].shape == (log["t"].shape[0], n)
    r = idim.identify_arrays(
        str(ROOT / "examples" / "planar2" / "model.toml"),
        log["t"],
        log["q"],
        log["tau"],
        qd=log["qdr"],
        qdd=log["qddr"],
        processing={"derivatives": "logged", "drop_start": 0, "decimate": 1},
    )
    m = idim.Model.load(str(ROOT / "examples" / "planar2" / "model.toml"))
    truth = dict(zip(m.base_parameters().names, m.base_parameters().values))
    for name, v in zip(r.names, r.values):
        if abs(truth[name]) > 1e-3:
            assert v == pytest.approx(truth[name], rel=0.05), name
    with pytest.raises(ValueError, match="decimate"):
        idim.identify_arrays("planar2", log["t"], log["q"], log["tau"], processing={"decimate": -3})


def test_ilic_controller_steps_and_updates():
    ctrl = idim.IlicController.from_scenario(str(ROOT / "examples" / "planar2" / "ilic.toml"))
    names, chi = ctrl.estimates()
    assert len(names) == len(chi) > 0
    tau = ctrl.step(0.0, np.zeros(2))
    assert tau.shape == (2,) and np.isfinite(tau).all() and not ctrl.update_pending()
    assert ctrl.update() is None
    # One window of samples at the reference (t_obs of the scenario), then its solve.
    ctrl = idim.IlicController.from_scenario(str(ROOT / "examples" / "planar2" / "ilic.toml"))
    k = 0
    while not ctrl.update_pending():
        k += 1
        ctrl.step(k * 1e-3, np.zeros(2))
        assert k < 200_000
    record = ctrl.update()
    assert record["k"] == 1 and len(record["chi"]) == len(names) and not ctrl.update_pending()
    with pytest.raises(ValueError, match=r"\(2,\)"):
        ctrl.step(0.001, np.zeros(3))


def test_the_ilic_controller_with_its_worker_thread_gives_the_inline_records():
    path = str(ROOT / "examples" / "planar2" / "ilic.toml")
    inline, threaded = idim.IlicController.from_scenario(path), idim.IlicController.from_scenario(path)
    threaded.start_worker()
    with pytest.raises(RuntimeError, match="already runs"):
        threaded.start_worker()
    q = np.array([0.1, -0.2])
    inline_record = threaded_record = None
    k = 0
    while threaded_record is None:
        k += 1
        assert k < 400_000, "the worker returned no record"
        t = k * 1e-3
        tau_inline, tau_threaded = inline.step(t, q), threaded.step(t, q)
        if inline_record is None:
            # The same commands until the first update (inline: at once; threaded: when its
            # solve comes back, swap_delay being 0 here).
            np.testing.assert_array_equal(tau_inline, tau_threaded)
            if inline.update_pending():
                inline_record = inline.update()
        if threaded.update_pending():
            threaded_record = threaded.update()
    assert threaded.counts()["frozen"] == 1
    assert (inline_record["k"], inline_record["chi"], inline_record["estimate"]) == (threaded_record["k"], threaded_record["chi"], threaded_record["estimate"])


def test_bad_arrays_raise_value_error_with_the_shape_expected():
    m = idim.Model.load("tx40")
    z = np.zeros(6)
    with pytest.raises(ValueError, match=r"expected shape \(6,\) or \(N, 6\), got \(5,\)"):
        m.rnea(np.zeros(5), z, z)
    with pytest.raises(ValueError, match=r"\(N, 6\), got \(4, 3\)"):
        m.regressor(np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        m.rnea(np.full(6, math.nan), z, z)
    with pytest.raises(ValueError, match="dtype"):
        m.mass_matrix(np.array(["a"] * 6))
    with pytest.raises(ValueError, match="dtype"):
        m.rnea(z + 1j, z, z)
    with pytest.raises(ValueError, match="same number of rows"):
        m.rnea(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="coulomb"):
        m.rnea(z, z, z, coulomb="viscous")
    with pytest.raises(FileNotFoundError, match="no-such-model"):
        idim.Model.load("no-such-model.toml")
    with pytest.raises(FileNotFoundError, match="nothing.toml"):
        idim.identify(ROOT / "nothing.toml")
    # Files of gigabytes are refused by size, never read whole (an allocation failure aborts).
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        big = Path(d) / "sparse.urdf"
        with open(big, "wb") as f:
            f.truncate(8 << 30)
        with pytest.raises(ValueError, match="more than 256 MiB"):
            idim.Model.load(str(big))
        cfg = Path(d) / "big.toml"
        log = Path(d) / "sparse.csv"
        with open(log, "wb") as f:
            f.truncate(8 << 30)
        cfg.write_text(f'model = "planar2"\ndata = "{log}"\n')
        with pytest.raises(ValueError, match="the most idim reads as a log"):
            idim.identify(str(cfg))
    # out= of the wrong shape or type: the shape and dtype expected, not pyo3's cast message.
    q = np.zeros((4, 6))
    for wrong in [np.zeros(10), np.zeros((24, 84), dtype=np.float32), np.zeros((24, 83)), [0.0] * 10]:
        with pytest.raises(ValueError, match=r"shape \(24, 84\)"):
            m.regressor(q, q, q, out=wrong)
    b = m.base_parameters()
    chi = m.standard_parameters()
    chi[3] = math.nan
    with pytest.raises(ValueError, match="NaN"):
        b.base_values(chi)


def test_names_files_and_settings_raise_the_exception_a_python_user_expects():
    log = idim.simulate(str(ROOT / "examples" / "planar2" / "scenario.toml"))
    r = idim.identify_arrays("planar2", log["t"], log["q"], log["tau"])
    with pytest.raises(KeyError, match="no such identified parameter"):
        r["NOPE"]
    with pytest.raises(ValueError, match=r"(?s)setting processing.no_such_key: .*unknown field `no_such_key`"):
        idim.identify_arrays("planar2", log["t"], log["q"], log["tau"], processing={"no_such_key": 1})
    with pytest.raises(ValueError, match=r"setting processing.bad key"):
        idim.identify_arrays("planar2", log["t"], log["q"], log["tau"], processing={"bad key": 1})


def test_the_ilic_controller_from_another_thread_and_time_running_backwards():
    import threading

    ctrl = idim.IlicController.from_scenario(str(ROOT / "examples" / "planar2" / "ilic.toml"))
    ctrl.step(0.0, np.zeros(2))
    out = []

    def other():
        try:
            out.append(ctrl.step(0.001, np.zeros(2)))
        except BaseException as e:  # noqa: BLE001 - the test is that nothing escapes `Exception`
            out.append(e)

    t = threading.Thread(target=other)
    t.start()
    t.join()
    assert isinstance(out[0], np.ndarray) and out[0].shape == (2,), out
    with pytest.raises(ValueError, match="backwards"):
        ctrl.step(0.0005, np.zeros(2))
