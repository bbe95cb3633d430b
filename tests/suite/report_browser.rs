//! The HTML reports in a real browser: headless Chromium renders the EMPS, TX40 and IDIM-ILIC
//! pages; the check fails on a page whose script did not run to its end (a JavaScript error)
//! or a blank screenshot. Without a Chromium the test says so and passes, unless
//! `IDIM_REQUIRE_BROWSER` is set (as `.ci/run` does after installing it).

use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("IDIM_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"].iter().map(PathBuf::from).find(|p| p.exists())
}

fn browser(bin: &Path, profile: &Path, args: &[&str]) -> std::process::Output {
    Command::new(bin)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--enable-logging=stderr", "--v=0"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .output()
        .expect("chromium runs")
}

fn check_page(bin: &Path, page: &Path, name: &str) {
    let dir = page.parent().unwrap();
    let url = format!("file://{}", page.display());
    let dom = browser(bin, &dir.join("profile-dom"), &["--window-size=1400,1000", "--dump-dom", &url]);
    let (out, err) = (String::from_utf8_lossy(&dom.stdout), String::from_utf8_lossy(&dom.stderr));
    assert!(out.contains("data-ready=\"1\""), "{name}: the page's script did not finish (a JavaScript error?): {err}");
    assert!(out.contains("data-overflow=\"0\""), "{name}: the page scrolls sideways at 1400 px");
    assert!(!err.contains("Uncaught"), "{name}: JavaScript error: {err}");
    // Every interactive figure drawn (uPlot, inlined: the page needs no network).
    let html = std::fs::read_to_string(page).unwrap();
    let figures = html.matches("data-chart=\"").count();
    if figures > 0 {
        assert!(out.contains(&format!("data-charts=\"{figures}\"")), "{name}: {figures} interactive figures in the page, not all drawn");
        assert!(!html.contains("src=\"http") && !html.contains("href=\"http"), "{name}: the page loads something from the network");
    }
    // Kept as the test's artefact, beside the build (target/tmp/browser/NAME.png).
    let artefacts = Path::new(env!("CARGO_TARGET_TMPDIR")).join("browser");
    std::fs::create_dir_all(&artefacts).unwrap();
    let png = artefacts.join(format!("{name}.png"));
    let _ = std::fs::remove_file(&png);
    let shot = browser(bin, &dir.join("profile-shot"), &["--window-size=1400,3000", &format!("--screenshot={}", png.display()), &url]);
    assert!(png.exists(), "{name}: no screenshot: {}", String::from_utf8_lossy(&shot.stderr));
    let img = image::open(&png).unwrap().to_rgb8();
    let (mut colors, mut ink) = (std::collections::HashSet::new(), 0usize);
    for p in img.pixels().step_by(7) {
        colors.insert(p.0);
        if p.0 != [255, 255, 255] {
            ink += 1;
        }
    }
    let share = ink as f64 / (img.pixels().len() / 7) as f64;
    eprintln!("{name}: {} colours, {:.1} % ink; screenshot {}", colors.len(), 100.0 * share, png.display());
    assert!(colors.len() > 20 && share > 0.02, "{name}: a blank page ({} colours, {share} ink)", colors.len());
}

#[test]
fn reports_render_in_a_real_browser() {
    let Some(bin) = chromium() else {
        assert!(std::env::var_os("IDIM_REQUIRE_BROWSER").is_none(), "IDIM_REQUIRE_BROWSER is set but no Chromium was found");
        eprintln!("no Chromium here: the browser check is skipped");
        return;
    };
    let root = std::env::temp_dir().join(format!("idim-report-{}", std::process::id()));
    for (name, args) in [("emps", vec!["identify", "emps/identify.toml"]), ("tx40", vec!["identify", "tx40/identify-real.toml"]), ("tx40-consistent", vec!["identify", "tx40/identify-real-consistent.toml"])] {
        let dir = root.join(name);
        let cfg = example(args[1]).display().to_string();
        let (code, _, err) = idim_cli(&[args[0], &cfg, "--report", &dir.display().to_string()]);
        assert_eq!(code, 0, "{err}");
        check_page(&bin, &dir.join("index.html"), name);
        if name == "tx40-consistent" {
            let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
            assert!(html.contains("Physically consistent estimate") && html.contains("divergence from prior"), "the consistent section is missing");
            assert!(html.contains("the IDIM-LS estimate, unconstrained; the physically consistent one"), "the base parameters' table does not say which estimate it holds");
        }
    }
    let dir = root.join("ilic");
    let (code, _, err) = idim_cli(&["ilic", "--report", &dir.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    check_page(&bin, &dir.join("index.html"), "ilic");
    // The exciting trajectory's page (the README's `idim excite tx40 ... --report`).
    let dir = root.join("excite");
    std::fs::create_dir_all(&dir).unwrap();
    let (code, _, err) = idim_cli(&["excite", "tx40", "-o", &dir.join("traj.toml").display().to_string(), "--report", &dir.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    check_page(&bin, &dir.join("index.html"), "excite");
    // The TX40's 52 parameters: every one in the page, which does not scroll sideways.
    let dir = root.join("ilic-tx40");
    let (code, _, err) = idim_cli(&["ilic", &example("tx40/ilic.toml").display().to_string(), "--report", &dir.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    check_page(&bin, &dir.join("index.html"), "ilic-tx40");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let model = idim::model::load_model(example("tx40/model.toml")).unwrap();
    let pm = idim::parameters::ParameterModel::new(&model, idim::parameters::FrictionModel::Symmetric, false).unwrap();
    for n in &pm.names {
        assert!(html.contains(&format!("<td class=\"l\">{n}</td>")), "{n} is not in the ILIC page");
    }
    assert!(html.contains("the 6 of 52 parameters furthest from the truth"));
    // The heat map: one cell per parameter and window (6 windows), each with its value.
    assert!(html.contains("Convergence of every parameter"));
    for n in &pm.names {
        assert_eq!(html.matches(&format!("<title>{n}: k=")).count(), 6, "{n}'s row of the heat map");
    }
}

#[test]
fn the_ilic_page_plots_the_parameters_named_by_show() {
    let dir = std::env::temp_dir().join(format!("idim-report-show-{}", std::process::id()));
    let d = dir.display().to_string();
    let (code, _, err) = idim_cli(&["ilic", "--report", &d, "--show", "Fv1,Fc1"]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("the 2 parameters named by --show, of 3"), "the note saying which are shown");
    for name in ["Fv1", "Fc1"] {
        assert!(html.contains(&format!("\"title\":\"{name}: chi_hat - truth after each window\"")), "{name}'s figure");
    }
    assert!(!html.contains("\"title\":\"M1R: chi_hat - truth"), "M1R was not named");
    // A name the run does not have: refused by name, with the names there are.
    let (code, _, err) = idim_cli(&["ilic", "--report", &d, "--show", "M9"]);
    assert_eq!(code, 1);
    assert!(err.contains("--show") && err.contains("`M9`") && err.contains("M1R, Fv1, Fc1"), "{err}");
}

#[test]
fn reports_are_self_contained() {
    let dir = std::env::temp_dir().join(format!("idim-report-sc-{}", std::process::id()));
    let (code, _, err) = idim_cli(&["identify", &example("emps/identify.toml").display().to_string(), "--report", &dir.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for remote in ["src=\"http", "href=\"http", "<link", "<script src", "@import"] {
        assert!(!html.contains(remote), "a network resource: {remote}");
    }
    for needle in ["Settings used", "Warnings", "Base parameters", "Regrouping relations", "Measured and predicted torque", "Residual", "<svg", "M1R"] {
        assert!(html.contains(needle), "{needle}");
    }
}
