"""idim: dynamic identification (IDIM-LS, IDIM-ILIC) and computed-torque control of robots.

Python bindings of the idim Rust crate, which stays the source of truth: this module checks
the arrays it is given (shape, dtype, NaN: ``ValueError`` naming the shape expected) and calls
the compiled kernels with the GIL released, batches split over threads.

>>> import idim
>>> m = idim.Model.load("tx40")
>>> tau = m.rnea(q, qd, qdd)            # (n,) or (N, n)
>>> W = m.regressor(q, qd, qdd)         # (n, Ns) or (N n, Ns)
>>> r = idim.identify("examples/emps/identify.toml")
>>> r.values, r.percent_std, r.to_dict()
"""

from __future__ import annotations

import json as _json
import os as _os
import re as _re
from typing import Any, Dict, List, Optional

import numpy as _np

from . import _idim

__all__ = [
    "Model",
    "BaseParameters",
    "Result",
    "IlicController",
    "ilic_controller",
    "identify",
    "identify_arrays",
    "simulate",
]

BaseParameters = _idim.BaseParameters
IlicController = _idim.IlicController


def _array(x: Any, name: str, n: int) -> "tuple[_np.ndarray, bool]":
    """`x` as a C-contiguous float64 `(N, n)` array, and whether it was batched."""
    a = _np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name}: expected real numbers (shape ({n},) or (N, {n})), got dtype {a.dtype}")
    if a.ndim == 1:
        if a.shape[0] != n:
            raise ValueError(f"{name}: expected shape ({n},) or (N, {n}), got {a.shape}")
        batched = False
        a = a.reshape(1, n)
    elif a.ndim == 2:
        if a.shape[1] != n:
            raise ValueError(f"{name}: expected shape ({n},) or (N, {n}), got {a.shape}")
        batched = True
    else:
        raise ValueError(f"{name}: expected shape ({n},) or (N, {n}), got {a.shape}")
    a = _np.ascontiguousarray(a, dtype=_np.float64)
    if not _np.isfinite(a).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return a, batched


def _states(n: int, **arrays: Any) -> "tuple[List[_np.ndarray], bool]":
    out, kinds = [], set()
    for name, x in arrays.items():
        a, b = _array(x, name, n)
        out.append(a)
        kinds.add(b)
    if len(kinds) > 1:
        raise ValueError(f"{', '.join(arrays)}: give all as ({n},) or all as (N, {n})")
    rows = {a.shape[0] for a in out}
    if len(rows) > 1:
        raise ValueError(f"{', '.join(arrays)}: expected the same number of rows, got {[a.shape[0] for a in out]}")
    return out, kinds.pop()


class Model:
    """A robot model (TOML, URDF, or a built-in example: ``tx40``, ``planar2``, ``emps``).

    The dynamics take one state (``(n,)`` arrays) or a batch (``(N, n)`` arrays); ``coulomb``
    is ``"sign"`` (default) or ``"smooth"`` with ``alpha``; ``threads=0`` uses every core.
    """

    def __init__(self, inner: "_idim.Model"):
        self._m = inner

    @staticmethod
    def load(source: str) -> "Model":
        """Load a model file (TOML or URDF) or a built-in example by name."""
        return Model(_idim.Model.load(str(source)))

    @property
    def name(self) -> str:
        return self._m.name

    @property
    def dof(self) -> int:
        """Number of joints."""
        return self._m.dof

    @property
    def names(self) -> List[str]:
        """Joint names."""
        return self._m.names

    @property
    def standard_names(self) -> List[str]:
        """Names of the standard parameters (the regressor's columns)."""
        return self._m.standard_names

    def standard_parameters(self) -> _np.ndarray:
        """The model's standard parameter values, in the regressor's column order."""
        return self._m.standard_parameters()

    def rnea(self, q, qd, qdd, coulomb: str = "sign", alpha: float = 1000.0, threads: int = 0) -> _np.ndarray:
        """Joint torques (inverse dynamics, friction included): ``(n,)`` or ``(N, n)``."""
        (q, qd, qdd), batched = _states(self.dof, q=q, qd=qd, qdd=qdd)
        tau = self._m._rnea(q, qd, qdd, coulomb, alpha, threads)
        return tau if batched else tau[0]

    def regressor(self, q, qd, qdd, coulomb: str = "sign", alpha: float = 1000.0, threads: int = 0, out: Optional[_np.ndarray] = None) -> _np.ndarray:
        """Standard regressor ``IDM_st``: ``(n, Ns)``, or ``(N n, Ns)`` for a batch (state ``s``
        in rows ``s n .. s n + n``). ``regressor @ standard_parameters() == rnea``. With ``out``
        (a C-contiguous float64 array of that shape) it is written there and returned: a loop
        over batches then allocates nothing."""
        (q, qd, qdd), _ = _states(self.dof, q=q, qd=qd, qdd=qdd)
        if out is None:
            return self._m._regressor(q, qd, qdd, coulomb, alpha, threads)
        shape = (q.shape[0] * self.dof, len(self.standard_names))
        if not isinstance(out, _np.ndarray) or out.dtype != _np.float64 or out.shape != shape or not (out.flags.c_contiguous and out.flags.writeable):
            got = f"{type(out).__name__} {getattr(out, 'dtype', '')} {getattr(out, 'shape', '')}".strip()
            raise ValueError(f"out: expected a writeable C-contiguous float64 array of shape {shape}, got {got}")
        self._m._regressor_into(q, qd, qdd, out, coulomb, alpha, threads)
        return out

    def mass_matrix(self, q, threads: int = 0) -> _np.ndarray:
        """Joint-space inertia matrix ``M(q)``: ``(n, n)`` or ``(N, n, n)``."""
        (q,), batched = _states(self.dof, q=q)
        m = self._m._mass_matrix(q, threads)
        return m if batched else m[0]

    def forward_dynamics(self, q, qd, tau, coulomb: str = "sign", alpha: float = 1000.0, threads: int = 0) -> _np.ndarray:
        """Joint accelerations for torques ``tau``: ``(n,)`` or ``(N, n)``."""
        (q, qd, tau), batched = _states(self.dof, q=q, qd=qd, tau=tau)
        qdd = self._m._forward_dynamics(q, qd, tau, coulomb, alpha, threads)
        return qdd if batched else qdd[0]

    def base_parameters(self) -> "_idim.BaseParameters":
        """Base parameters: ``names``, ``expressions``, ``independent``, ``values``, ``select(W)``."""
        return self._m.base_parameters()

    def __repr__(self) -> str:
        return f"idim.Model({self.name!r}, dof={self.dof})"


class Result:
    """An IDIM-LS result: ``names``, ``values``, ``std``, ``percent_std``, ``relative_error_pct``,
    ``condition_number``, ``warnings``; ``to_dict()`` is the JSON of ``idim identify --json``,
    ``to_dataframe()`` a ``pandas.DataFrame`` of the parameters."""

    def __init__(self, report: Dict[str, Any]):
        self._r = report
        p = report["parameters"]
        nan = float("nan")
        self.names: List[str] = [e["name"] for e in p]
        self.values = _np.array([e["value"] if e["value"] is not None else nan for e in p])
        self.std = _np.array([e["std"] if e["std"] is not None else nan for e in p])
        self.percent_std = _np.array([e["std_pct"] if e["std_pct"] is not None else nan for e in p])
        self.excited: List[bool] = [e["excited"] for e in p]
        self.relative_error_pct: float = report["relative_error_pct"]
        self.condition_number: float = report["condition_number"]
        self.warnings: List[str] = report["warnings"]
        self.validation: Optional[Dict[str, Any]] = report.get("validation")

    def to_dict(self) -> Dict[str, Any]:
        """The structure of ``idim identify --json``."""
        return _json.loads(_json.dumps(self._r))

    def to_dataframe(self):
        """The parameters as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame({"value": self.values, "std": self.std, "percent_std": self.percent_std, "excited": self.excited}, index=self.names)

    def __getitem__(self, name: str) -> float:
        if name not in self.names:
            raise KeyError(f"{name!r}: no such identified parameter (the parameters: {', '.join(self.names)})")
        return float(self.values[self.names.index(name)])

    def __repr__(self) -> str:
        return f"idim.Result({len(self.names)} parameters, relative error {self.relative_error_pct:.4f} %)"


def ilic_controller(model: str, reference: Any, rate: float, omega: float, xi: float = 1.0, alpha: float = 1000.0, torque_limit: Optional[List[float]] = None, **ilic: Any) -> IlicController:
    """IDIM-ILIC for an external plant (a robot, MuJoCo), without a scenario file.

    ``model``: the controller's model (file or built-in name); its parameters are the start
    ``chi_hat^0``, and a parameter no window updates keeps the model's value. ``reference``: a
    design of ``idim excite -o X.toml`` (a ``.toml`` path), a log of samples (a ``.csv`` or
    ``.mat`` path with columns ``t``, ``q1..qn``), or a dict as a scenario's ``[trajectory]``
    table. ``rate`` [Hz], ``omega`` [rad/s] and ``xi``: the loop and its CTC gains;
    ``torque_limit`` per joint; ``ilic``: the ``[ilic]`` settings (``t_obs``, ``sigma_max``,
    ``lowpass``, ``keep_every``, ``coulomb`` (default ``"sign"``), ``consistency``, ...).
    ``update()`` returns each window's dict, ``updated_names`` the parameters put in."""
    n = Model.load(model).dof
    if isinstance(reference, (str, _os.PathLike)):
        path = str(reference)
        if path.lower().endswith((".csv", ".mat")):
            reference = {"kind": "table", "file": path, "columns": [f"q{j + 1}" for j in range(n)], "t": "t"}
        else:
            reference = {"kind": "file", "file": path}
    if not isinstance(reference, dict):
        raise ValueError("reference: expected a file name or a dict like a scenario's [trajectory] table")
    lines = [f"rate = {_toml_value(float(rate))}", f"omega = {_toml_value(float(omega))}", f"xi = {_toml_value(float(xi))}", f"alpha = {_toml_value(float(alpha))}"]
    if torque_limit is not None:
        lines.append(f"torque_limit = {_toml_value([float(v) for v in torque_limit])}")
    lines.append("[ilic]")
    lines += [f"{_json.dumps(str(k))} = {_toml_value(v)}" for k, v in ilic.items()]
    lines.append("[trajectory]")
    lines += [f"{_json.dumps(str(k))} = {_toml_value(v)}" for k, v in reference.items()]
    return IlicController.from_toml(str(model), "\n".join(lines) + "\n")


def identify(config: str, write_model: Optional[str] = None) -> Result:
    """IDIM-LS on a config file (as ``idim identify CONFIG``); ``write_model`` writes the
    identified model (``.toml``, ``.urdf`` or ``.xml`` for MJCF) as ``--write-model`` does."""
    return Result(_json.loads(_idim._identify(str(config), None if write_model is None else str(write_model))))


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, _np.integer, _np.floating)):
        return repr(float(v)) if isinstance(v, (float, _np.floating)) else str(int(v))
    if isinstance(v, str):
        return _json.dumps(v)
    if isinstance(v, (list, tuple, _np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"setting value {v!r}: expected a number, a string, a bool or a list")


def identify_arrays(model: str, t, q, tau, qd=None, qdd=None, **settings: Dict[str, Any]) -> Result:
    """IDIM-LS on arrays: ``t (N,)``, ``q`` and ``tau`` ``(N, n)`` (optionally logged ``qd``,
    ``qdd``). ``model`` is a file or a built-in name; ``settings`` are the config's tables as
    dicts, e.g. ``processing={"decimate": 10}, estimation={"friction": "symmetric"}``."""
    if not isinstance(model, str):
        raise ValueError("model: expected a file name or a built-in example name")
    lines = [f"model = {_json.dumps(model)}"]
    where = ["model"]  # the setting on each line, to name it in an error
    for table, values in settings.items():
        if not isinstance(values, dict):
            raise ValueError(f"{table}: expected a dict of settings")
        lines.append(f"[{_json.dumps(table)}]")
        where.append(table)
        for k, v in values.items():
            lines.append(f"{_json.dumps(str(k))} = {_toml_value(v)}")
            where.append(f"{table}.{k}")
    n = Model.load(model).dof
    t = _np.asarray(t)
    if t.ndim != 1 or t.dtype.kind not in "fiu":
        raise ValueError(f"t: expected shape (N,) of real numbers, got {t.shape} {t.dtype}")
    t = _np.ascontiguousarray(t, dtype=_np.float64)
    if not _np.isfinite(t).all():
        raise ValueError("t: contains NaN or infinite values")
    q, _ = _array(q, "q", n)
    tau, _ = _array(tau, "tau", n)
    qd = None if qd is None else _array(qd, "qd", n)[0]
    qdd = None if qdd is None else _array(qdd, "qdd", n)[0]
    try:
        return Result(_json.loads(_idim._identify_arrays("\n".join(lines) + "\n", t, q, tau, qd, qdd)))
    except ValueError as e:
        # The config is built here: name the setting, not a line of text the user never saw.
        m = _re.search(r"line (\d+)", str(e))
        if m and 0 < int(m.group(1)) <= len(where):
            raise ValueError(f"setting {where[int(m.group(1)) - 1]}: {e}") from None
        raise


def simulate(scenario: str) -> Dict[str, _np.ndarray]:
    """Closed-loop simulation of a scenario file: ``t (N,)`` and ``qr, qdr, qddr, q, q_true,
    qd_true, tau, u`` as ``(N, n)`` arrays (the columns of ``idim simulate -o``)."""
    return _idim._simulate(str(scenario))
