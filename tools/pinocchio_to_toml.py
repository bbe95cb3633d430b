#!/usr/bin/env python3
"""Convert shared/reference/pinocchio/*/model.json (Craig's MDH names) to idim's TOML model
format (Khalil's names: Khalil d = Craig a, Khalil r = Craig d, theta = theta_offset).
Run once; the outputs are committed under tests/data/pinocchio/."""
import json, sys, pathlib

def convert(src: pathlib.Path, dst: pathlib.Path):
    m = json.loads((src / "model.json").read_text())
    fr = m.get("friction") or {}
    out = [f'name = "pinocchio_seed{m["seed"]}_dof{m["dof"]}"',
           f'gravity = [{", ".join(repr(float(g)) for g in m["gravity"])}]', ""]
    for j, (g, link) in enumerate(zip(m["mdh"], m["links"])):
        out += ["[[joint]]", f'name = "j{j+1}"',
                f'type = "{"revolute" if g["type"] == "R" else "prismatic"}"',
                f'alpha = {g["alpha"]!r}', f'd = {g["a"]!r}',
                f'theta = {g["theta_offset"]!r}', f'r = {g["d"]!r}', "[joint.params]"]
        for k, v in link["standard_khalil"].items():
            out.append(f"{k} = {v!r}")
        if fr:
            out.append(f'Fv = {fr["Fv"][j]!r}')
            out.append(f'Fc = {fr["Fc"][j]!r}')
        out.append("")
    dst.mkdir(parents=True, exist_ok=True)
    (dst / "model.toml").write_text("\n".join(out))

if __name__ == "__main__":
    shared = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/reference/pinocchio")
    for d in sorted(shared.iterdir()):
        if d.is_dir():
            convert(d, pathlib.Path("tests/data/pinocchio") / d.name)
