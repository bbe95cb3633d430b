//! `idim identify` end to end: JSON shape, plot, written model, and config errors.

use crate::common::*;


#[test]
fn identify_writes_json_plot_and_model() {
    let dir = std::env::temp_dir().join(format!("idim-cli-id-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (json, png, svg, model) = (dir.join("r.json"), dir.join("r.png"), dir.join("r.svg"), dir.join("m.toml"));
    let cfg = example("emps/identify.toml").display().to_string();
    let (code, out, err) = idim_cli(&[
        "identify", &cfg, "--json", &json.display().to_string(), "--plot", &png.display().to_string(),
        "--write-model", &model.display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("M1R") && out.contains("95.1089"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let p = &v["parameters"][0];
    assert_eq!(p["name"], "M1R");
    assert!((p["value"].as_f64().unwrap() - 95.1089).abs() < 0.01);
    assert!(p["std"].as_f64().unwrap() > 0.0 && p["std_pct"].as_f64().unwrap() > 0.0);
    assert_eq!(v["rows"], 2480);
    assert!((v["validation"]["relative_error_pct"].as_f64().unwrap() - 5.9824).abs() < 0.01);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // The written model predicts with the identified values: M1R went into M1.
    let m = idim::model::load_model(&model).unwrap();
    assert!((m.joint(0).params.0[9] - 95.1089).abs() < 1e-3);
    assert!((m.joint(0).params.0[11] - 203.5034).abs() < 1e-3);
    let (code, _, err) = idim_cli(&["identify", &cfg, "--plot", &svg.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

#[test]
fn identify_config_errors_are_clear() {
    let dir = std::env::temp_dir().join(format!("idim-cli-idc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let emps = example("emps").display().to_string();
    let cases = [
        ("typo.toml", format!("model = \"{emps}/model.toml\"\ndata = \"{emps}/DATA_EMPS.mat\"\n[processing]\ndecimat = 10\n"), "decimat"),
        ("nodata.toml", format!("model = \"{emps}/model.toml\"\n"), "no estimation data"),
        ("missing.toml", format!("model = \"{emps}/model.toml\"\ndata = \"{emps}/DATA_EMPS.mat\"\n"), "missing variable `q1`"),
        ("v73.toml", format!("model = \"{emps}/model.toml\"\ndata = \"{emps}/model.toml.mat\"\n"), "model.toml.mat"),
        ("cutoff.toml", format!("model = \"{emps}/model.toml\"\ndata = \"{emps}/DATA_EMPS.mat\"\n[columns]\nq=[\"qm\"]\ntau=[\"vir\"]\n[processing]\nlowpass_cutoff = 900.0\n"), "Nyquist"),
    ];
    for (name, text, needle) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let (code, _, err) = idim_cli(&["identify", &p.display().to_string()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{name}: {err}");
    }
}
