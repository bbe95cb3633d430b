#!/usr/bin/env python3
"""Identify a fleet's logs on Dask and flag the robots whose friction or mass moved.

Layout: one identification config (a TOML template: `model`, `[columns]`, `[processing]`,
`[estimation]`, no `data`) for every robot, and a directory of logs `LOGS/<robot>/<date>.csv`
(dates sort as text, e.g. 2026-12-15). Every log is identified by IDIM-LS (`idim`, the GIL
released) as one Dask task; the result is one table (robot, date, each base parameter and
its %sigma, the relative error), and a list of the robots whose friction (`Fv*`, `Fc*`) or
mass-like parameters (`M*`) moved beyond a bound since their previous log.

    python examples/fleet/fleet.py LOGS --config robot.toml --out fleet.csv        # LocalCluster
    python examples/fleet/fleet.py LOGS --config robot.toml --scheduler tcp://host:8786

A sample fleet to run it on: `python examples/fleet/make_logs.py DIR` (three simulated arms,
one of which drifts). Python 3.9 and 3.10 need `pip install tomli` (3.11 has `tomllib`).

On a real cluster every worker needs `pip install idim` (this repository) and the log files
at the same paths (a shared file system).
"""

from __future__ import annotations

import argparse
import csv
import sys
try:
    import tomllib  # Python 3.11+
except ModuleNotFoundError:  # 3.9, 3.10: the same parser, packaged
    import tomli as tomllib
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np


def find_logs(root: Path) -> List[Dict[str, str]]:
    """`root/<robot>/<date>.csv` as jobs, sorted by robot then date."""
    jobs = []
    for robot in sorted(p for p in root.iterdir() if p.is_dir()):
        for log in sorted(robot.glob("*.csv")):
            jobs.append({"robot": robot.name, "date": log.stem, "path": str(log)})
    if not jobs:
        raise SystemExit(f"{root}: no <robot>/<date>.csv logs")
    return jobs


def load_template(path: Path) -> Dict[str, Any]:
    cfg = tomllib.loads(path.read_text())
    if "data" in cfg:
        raise SystemExit(f"{path}: the fleet template must not set `data` (each log is one task)")
    model = cfg.get("model")
    if not isinstance(model, str):
        raise SystemExit(f"{path}: `model` must name a model file or a built-in example")
    candidate = (path.parent / model)
    cfg["model"] = str(candidate.resolve()) if candidate.exists() else model
    return cfg


def identify_one(job: Dict[str, str], cfg: Dict[str, Any]) -> Dict[str, Any]:
    """One Dask task: read a log's columns and run IDIM-LS on it."""
    import idim

    n = idim.Model.load(cfg["model"]).dof
    cols = cfg.get("columns", {})
    table = np.genfromtxt(job["path"], delimiter=",", names=True)

    def pick(key: str, default: str) -> Optional[np.ndarray]:
        names = cols.get(key, [f"{default}{j + 1}" for j in range(n)])
        if not all(c in table.dtype.names for c in names):
            return None
        return np.column_stack([table[c] for c in names])

    t = table[cols.get("t", "t")]
    q, tau = pick("q", "q"), pick("tau", "tau")
    if q is None or tau is None:
        raise ValueError(f"{job['path']}: missing position or torque columns")
    settings = {k: v for k, v in cfg.items() if isinstance(v, dict) and k != "columns"}
    r = idim.identify_arrays(cfg["model"], t, q, tau, qd=pick("qd", "qd"), qdd=pick("qdd", "qdd"), **settings)
    return {
        "robot": job["robot"],
        "date": job["date"],
        "names": r.names,
        "values": [float(v) for v in r.values],
        "percent_std": [float(p) for p in r.percent_std],
        "relative_error_pct": r.relative_error_pct,
    }


def is_friction(name: str) -> bool:
    return name.startswith(("Fv", "Fc"))


def is_mass(name: str) -> bool:
    return name.startswith("M")


def flag_drift(rows: List[Dict[str, Any]], friction_bound: float, mass_bound: float, max_percent_std: float) -> Dict[str, List[str]]:
    """Per robot, the parameters that moved beyond their bound (relative change) since the
    robot's previous log; only parameters identified to better than `max_percent_std` count."""
    flags: Dict[str, List[str]] = {}
    previous: Dict[str, Dict[str, Any]] = {}
    for row in sorted(rows, key=lambda r: (r["robot"], r["date"])):
        before = previous.get(row["robot"])
        previous[row["robot"]] = row
        if before is None:
            continue
        for name, v, p in zip(row["names"], row["values"], row["percent_std"]):
            if not (is_friction(name) or is_mass(name)) or name not in before["names"]:
                continue
            k = before["names"].index(name)
            v0, p0 = before["values"][k], before["percent_std"][k]
            if not (p < max_percent_std and p0 < max_percent_std) or v0 == 0.0:
                continue
            change = abs(v - v0) / abs(v0)
            bound = friction_bound if is_friction(name) else mass_bound
            if change > bound:
                flags.setdefault(row["robot"], []).append(f"{name} {v0:.4g} -> {v:.4g} ({100 * change:+.1f} %) between {before['date']} and {row['date']}")
    return flags


def write_table(rows: List[Dict[str, Any]], path: Path) -> None:
    names = rows[0]["names"]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["robot", "date"] + names + [f"%sigma {n}" for n in names] + ["relative_error_pct"])
        for r in sorted(rows, key=lambda r: (r["robot"], r["date"])):
            w.writerow([r["robot"], r["date"]] + r["values"] + r["percent_std"] + [r["relative_error_pct"]])


def run(logs: Path, config: Path, scheduler: Optional[str] = None, workers: int = 2, friction_bound: float = 0.1, mass_bound: float = 0.05, max_percent_std: float = 5.0, out: Optional[Path] = None):
    """Identify every log on Dask; returns (rows, flags)."""
    from dask.distributed import Client, LocalCluster

    try:  # Workers of a real cluster import idim, not this script: ship the task by value.
        import cloudpickle

        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    except (ImportError, ValueError, KeyError):
        pass
    jobs = find_logs(logs)
    cfg = load_template(config)
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=False, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = client.map(identify_one, jobs, cfg=cfg, pure=False)
        rows = client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if out is not None:
        write_table(rows, out)
    return rows, flag_drift(rows, friction_bound, mass_bound, max_percent_std)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("logs", type=Path, help="directory of <robot>/<date>.csv logs")
    ap.add_argument("--config", type=Path, required=True, help="identification config template (no `data`)")
    ap.add_argument("--scheduler", help="address of a Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers")
    ap.add_argument("--friction-bound", type=float, default=0.1, help="relative change of Fv, Fc that flags a robot")
    ap.add_argument("--mass-bound", type=float, default=0.05, help="relative change of M* parameters that flags a robot")
    ap.add_argument("--max-percent-std", type=float, default=5.0, help="only parameters identified better than this count")
    ap.add_argument("--out", type=Path, default=Path("fleet.csv"), help="the table (CSV)")
    a = ap.parse_args(argv)
    rows, flags = run(a.logs, a.config, a.scheduler, a.workers, a.friction_bound, a.mass_bound, a.max_percent_std, a.out)
    print(f"{len(rows)} logs of {len({r['robot'] for r in rows})} robots identified; table in {a.out}")
    for robot, why in sorted(flags.items()):
        print(f"FLAG {robot}: " + "; ".join(why))
    if not flags:
        print("no robot moved beyond the bounds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
