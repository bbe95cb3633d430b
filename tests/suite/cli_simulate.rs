//! `idim simulate` end to end, and its errors.

use crate::common::*;

#[test]
fn simulate_writes_a_log_that_identify_reads() {
    let dir = std::env::temp_dir().join(format!("idim-cli-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, png) = (dir.join("log.csv"), dir.join("sim.png"));
    let sc = example("planar2/scenario.toml").display().to_string();
    let (code, out, err) = idim_cli(&["simulate", &sc, "-o", &csv.display().to_string(), "--plot", &png.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("x real time") && out.contains("joint 2"), "{out}");
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // IDIM-LS on the simulated log (reference derivatives are in the log as qdr, qddr).
    let cfg = dir.join("id.toml");
    std::fs::write(
        &cfg,
        format!(
            "model = \"{}\"\ndata = \"{}\"\n[columns]\nqd = [\"qdr1\", \"qdr2\"]\nqdd = [\"qddr1\", \"qddr2\"]\n[processing]\nderivatives = \"logged\"\ndrop_start = 0\ndecimate = 1\n",
            example("planar2/model.toml").display(),
            csv.display()
        ),
    )
    .unwrap();
    let (code, out, err) = idim_cli(&["identify", &cfg.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("ZZ1R"), "{out}");
}

#[test]
fn scenario_errors_are_clear() {
    let dir = std::env::temp_dir().join(format!("idim-cli-sce-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plant = example("emps/paper-plant.toml").display().to_string();
    let cases = [
        ("kind.toml", format!("plant = \"{plant}\"\n[trajectory]\nkind = \"spiral\"\n[controller]\nkind = \"ctc\"\n"), "spiral"),
        ("init.toml", format!("plant = \"{plant}\"\n[trajectory]\nkind = \"emps\"\n[controller]\nkind = \"ctc\"\ninitial = {{ MASS = 1.0 }}\n"), "unknown parameter `MASS`"),
        ("rate.toml", format!("plant = \"{plant}\"\nrate = -1.0\n[trajectory]\nkind = \"emps\"\n[controller]\nkind = \"ctc\"\n"), "rate"),
    ];
    for (name, text, needle) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let (code, _, err) = idim_cli(&["simulate", &p.display().to_string()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{name}: {err}");
    }
}
