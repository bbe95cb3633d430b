//! The defaults corpus: logs idim was not tuned on, from its own closed-loop simulation, over
//! encoder noise, quantisation, torque noise, motion bands, sample rates, irregular stamps,
//! a torque logged as a current, and 1 to 7 joints. For each case, the identification with
//! every processing setting left to idim against the best of a grid of hand settings, both
//! judged by the torque error of their parameters on a held-out trajectory, averaged over
//! noise realisations (one realisation's error is a random draw whose spread is the
//! estimate's own standard deviation: the best of a grid on one draw is partly luck).
//!
//! `cargo run --release --example corpus -- [table|defaults|dump|landscape|spectrum|candidates|rules|mujoco] [--seeds R] [FILTER...]`
//! (`IDIM_CORPUS_DIR`: where the logs go, `target/corpus` by default; two runs side by side
//! need two directories).

mod cases;
mod score;

use cases::{config_text, simulate, write_log, Case, Irregular};
use idim::identification::{read_experiments, IdentifyConfig, IdentifyRun, Log};
use score::{Hand, Truth};

/// The corpus: each case one departure (or two) from a base case.
fn corpus() -> Vec<Case> {
    let mut v = Vec::new();
    let c = |name: &str, robot: &'static str, f: &dyn Fn(&mut Case)| {
        let mut x = Case::base(name, robot);
        f(&mut x);
        x
    };
    // One joint (the EMPS drive: metres).
    v.push(c("emps-1e-6m", "emps", &|x| x.encoder_noise = 1e-6));
    v.push(c("emps-quant", "emps", &|x| {
        x.encoder_noise = 0.0;
        x.counts = 50.0;
    }));
    // Two joints: encoder noise from none to 1e-3 rad.
    for (name, noise) in [("planar2-clean", 0.0), ("planar2-1e-5", 1e-5), ("planar2-1e-4", 1e-4), ("planar2-1e-3", 1e-3)] {
        v.push(c(name, "planar2", &|x| x.encoder_noise = noise));
    }
    v.push(c("planar2-0.1Hz", "planar2", &|x| {
        x.period = 20.0;
        x.harmonics = 2;
        x.duration = 80.0;
    }));
    v.push(c("planar2-5Hz", "planar2", &|x| {
        x.period = 2.0;
        x.harmonics = 10;
        x.duration = 20.0;
    }));
    v.push(c("planar2-100Hz", "planar2", &|x| x.rate = 100.0));
    v.push(c("planar2-10kHz", "planar2", &|x| {
        x.rate = 10_000.0;
        x.duration = 20.0;
    }));
    // Six joints.
    v.push(c("tx40-1e-4", "tx40", &|_| {}));
    for (name, counts) in [("tx40-q14", 16384.0), ("tx40-q17", 131072.0), ("tx40-q20", 1048576.0)] {
        v.push(c(name, "tx40", &|x| {
            x.encoder_noise = 0.0;
            x.counts = counts;
        }));
    }
    v.push(c("tx40-torque0.5", "tx40", &|x| x.torque_noise_pct = 0.5));
    v.push(c("tx40-torque5", "tx40", &|x| x.torque_noise_pct = 5.0));
    v.push(c("tx40-current", "tx40", &|x| x.current = true));
    v.push(c("tx40-2Hz", "tx40", &|x| {
        x.period = 5.0;
        x.harmonics = 10;
        x.duration = 20.0;
    }));
    v.push(c("tx40-jitter", "tx40", &|x| x.irregular = Some(Irregular { jitter: 1e-4, drop: 0.01, burst: 8 })));
    // Seven joints.
    v.push(c("arm7-1e-4", "examples/arm7/model.toml", &|_| {}));
    v.push(c("arm7-q18", "examples/arm7/model.toml", &|x| {
        x.encoder_noise = 0.0;
        x.counts = 262144.0;
    }));
    v.push(c("arm7-jitter", "examples/arm7/model.toml", &|x| x.irregular = Some(Irregular { jitter: 1e-4, drop: 0.02, burst: 8 })));
    v
}

/// One noise realisation of a case, simulated, written, identified with the defaults.
struct Draw {
    cfg: IdentifyConfig,
    run: IdentifyRun,
    logs: Vec<Log>,
    vlogs: Vec<Log>,
    truth: Truth,
    peaks: Vec<f64>,
}

fn draw(case: &Case, seed: u64) -> Result<Draw, String> {
    let case = Case { noise_seed: seed, ..case.clone() };
    // The logs' directory: `target/corpus`, or `IDIM_CORPUS_DIR` (two runs side by side).
    let dir = std::env::var_os("IDIM_CORPUS_DIR").map_or_else(|| cases::repo().join("target/corpus"), std::path::PathBuf::from);
    std::fs::create_dir_all(&dir).unwrap();
    let (est_log, val_log) = (simulate(&case, false), simulate(&case, true));
    let (est, val) = (dir.join(format!("{}-{seed}-est.csv", case.name)), dir.join(format!("{}-{seed}-val.csv", case.name)));
    write_log(&case, &est_log, &est);
    write_log(&case, &val_log, &val);
    let resample = if case.irregular.is_some() { format!("resample = {}", case.rate) } else { String::new() };
    let cfg = IdentifyConfig::parse(&config_text(&case, &est, &val, &resample), &cases::repo()).expect("a corpus config");
    let run = idim::identification::run(&cfg).map_err(|e| e.to_string())?;
    let truth = Truth::new(&case.model(), &run.parameters, &val_log);
    let logs = read_experiments(&cfg, &run.model, &cfg.data).unwrap();
    let vlogs = read_experiments(&cfg, &run.model, &cfg.validate).unwrap();
    Ok(Draw { peaks: score::peak_speeds(&est_log), cfg, run, logs, vlogs, truth })
}

impl Draw {
    fn hand(&self, h: &Hand) -> f64 {
        score::hand_error(&self.run.model, &self.run.parameters, &self.logs, &self.cfg.options, &self.peaks, &self.truth, h)
    }
    fn defaults(&self) -> f64 {
        self.truth.error_pct(self.run.identification.values())
    }
    /// The validation error a user measures: on the noisy held-out log, processed as the
    /// estimation was (the defaults' run, or a hand setting's).
    fn defaults_validation(&self) -> f64 {
        self.run.validation.as_ref().map_or(f64::NAN, |f| f.relative_error_pct)
    }
    fn hand_validation(&self, h: &Hand) -> f64 {
        let p = h.processing(&self.cfg.options.processing, &self.peaks);
        let opts = idim::identification::IdentifyOptions { processing: p.clone(), ..self.cfg.options.clone() };
        let Ok(id) = idim::identification::identify_experiments(&self.run.model, &self.run.parameters, &self.logs, &opts) else { return f64::NAN };
        idim::identification::cross_validate_experiments(&self.run.model, &self.run.parameters, id.values(), &self.vlogs, &p).map_or(f64::NAN, |f| f.relative_error_pct)
    }
    /// A selection's candidate's true model error: its cut-off, decimation and dead band given,
    /// the rest as the defaults derive it.
    fn candidate_truth(&self, c: &idim::identification::select::Candidate) -> f64 {
        let h = Hand { cutoff: c.lowpass_cutoff_hz[0], decimate: c.decimate[0], hold: true, dead_band: 0.02 };
        let mut p = h.processing(&self.cfg.options.processing, &self.peaks);
        p.min_velocity = None;
        p.dead_band_fraction = c.dead_band_fraction;
        let opts = idim::identification::IdentifyOptions { processing: p, ..self.cfg.options.clone() };
        idim::identification::identify_experiments(&self.run.model, &self.run.parameters, &self.logs, &opts).map_or(f64::NAN, |id| self.truth.error_pct(id.values()))
    }
    fn band(&self) -> f64 {
        self.logs[0].q.iter().map(|q| idim::signal::position_spectrum(q, self.logs[0].dt).band_hz).fold(0.0, f64::max)
    }
}

/// The root mean square of the errors over the draws.
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mode = if matches!(args.first().map(String::as_str), Some("table" | "landscape" | "spectrum" | "candidates" | "mujoco" | "rules" | "defaults" | "dump")) { args.remove(0) } else { "table".into() };
    let mut seeds = 4;
    if let Some(i) = args.iter().position(|a| a == "--seeds") {
        seeds = args[i + 1].parse().expect("--seeds R");
        args.drain(i..i + 2);
    }
    if mode == "mujoco" {
        return mujoco();
    }
    if mode == "table" {
        println!("| case | joints | rate [Hz] | band [Hz] | noise floor (rms) | band found [Hz] | defaults (first draw) | defaults: model error % | best hand setting | best hand: model error % | ratio | validation error %, defaults / hand |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    }
    if mode == "defaults" {
        println!("| case | defaults (first draw) | defaults: model error % | validation error % |");
        println!("|---|---|---|---|");
    }
    for case in corpus().into_iter().filter(|c| args.is_empty() || args.iter().any(|f| c.name.contains(f.as_str()))) {
        if mode == "defaults" {
            defaults_row(&case, seeds);
            continue;
        }
        if mode == "dump" {
            dump(&case, seeds);
            continue;
        }
        let draws: Vec<Draw> = match (0..seeds).map(|s| draw(&case, s)).collect::<Result<Vec<_>, _>>() {
            Ok(d) => d,
            Err(e) => {
                println!("| {} | refused: {e} |", case.name);
                continue;
            }
        };
        match mode.as_str() {
            "spectrum" => {
                let st = &draws[0].run.identification.observation.experiments[0].settled;
                let show = |f: &dyn Fn(&idim::signal::PositionSpectrum) -> f64| st.spectra.iter().map(|s| format!("{:.3e}", f(s))).collect::<Vec<_>>().join(" ");
                println!("{}: noise rms [{}] band [{}] noise-limited [{}]", case.name, show(&|s| s.noise_rms), show(&|s| s.band_hz), show(&|s| s.noise_limited_hz));
            }
            "landscape" => landscape(&case, &draws),
            "rules" => rule_variants(&case, &draws),
            "candidates" => {
                for d in &draws {
                    let Some(sel) = &d.run.identification.selection else { println!("{}: no selection", case.name); continue };
                    let mut line = format!("{}: chose {} |", case.name, sel.chosen);
                    for c in &sel.candidates {
                        let e = d.candidate_truth(c);
                        line += &format!(" {} {:.1}Hz/{} score {:.4} truth {:.4} |", c.label(), c.lowpass_cutoff_hz[0], c.decimate[0], c.score, e);
                    }
                    println!("{line}");
                }
            }
            _ => table_row(&case, &draws),
        }
    }
}

/// The grid's errors in units of the estimated band, relative to the best of them.
fn landscape(case: &Case, draws: &[Draw]) {
    let band = draws[0].band();
    let mut cells = Vec::new();
    for fcm in [2.0, 4.0, 8.0, 16.0, 32.0, 64.0] {
        for fdm in [2.0, 4.0, 8.0, 16.0, 32.0, 0.0] {
            let fc = fcm * band;
            if fc >= 0.45 * case.rate {
                continue;
            }
            let r = if fdm == 0.0 { 1 } else { ((0.4 * case.rate / (fdm * band)).floor() as usize).max(1) };
            let h = Hand { cutoff: fc, decimate: r, hold: true, dead_band: 0.02 };
            cells.push((fcm, fdm, rms(&draws.iter().map(|d| d.hand(&h)).collect::<Vec<_>>())));
        }
    }
    let best = cells.iter().map(|c| c.2).filter(|e| e.is_finite()).fold(f64::INFINITY, f64::min);
    let d = rms(&draws.iter().map(Draw::defaults).collect::<Vec<_>>());
    let mut line = format!("{} B={band:.3} best {best:.4} defaults {:.2}:", case.name, d / best);
    for (a, b, e) in cells {
        line += &format!(" {a}/{b}:{:.2}", e / best);
    }
    println!("{line}");
}

/// The defaults against the best hand setting: the grid searched on the draws, then both
/// judged on as many fresh draws (the best of a grid on the draws it was searched on is
/// optimistic by the spread of its cells).
fn table_row(case: &Case, draws: &[Draw]) {
    let (h, _) = score::best_hand(|h| rms(&draws.iter().map(|d| d.hand(h)).collect::<Vec<_>>()), case.band(), case.rate, draws[0].run.parameters.len(), draws[0].logs[0].len());
    let fresh: Vec<Draw> = (draws.len() as u64..2 * draws.len() as u64).map(|s| draw(case, s).expect("a fresh draw")).collect();
    let d = rms(&fresh.iter().map(Draw::defaults).collect::<Vec<_>>());
    let e = rms(&fresh.iter().map(|d| d.hand(&h)).collect::<Vec<_>>());
    let (dv, ev) = (rms(&fresh.iter().map(Draw::defaults_validation).collect::<Vec<_>>()), rms(&fresh.iter().map(|d| d.hand_validation(&h)).collect::<Vec<_>>()));
    let st = &fresh[0].run.identification.observation.experiments[0].settled;
    let noise = st.spectra.iter().map(|s| s.noise_rms).fold(0.0, f64::max);
    let shown = shown_setting(&fresh[0]);
    println!(
        "| {} | {} | {} | {:.2} | {} | {} | {} | {:.4} | {} | {:.4} | **{:.2}** | {:.3} / {:.3} |",
        case.name,
        fresh[0].run.model.dof(),
        case.rate,
        case.band(),
        idim::base::format_sig(noise, 2),
        idim::base::format_sig(st.excitation_hz, 3),
        shown,
        d,
        format!("{} Hz, /{}{}", idim::base::format_sig(h.cutoff, 4), h.decimate, if h.dead_band != 0.02 { format!(", db {:.0} %", 100.0 * h.dead_band) } else { String::new() }),
        e,
        d / e,
        dv,
        ev
    );
}

/// The settings a draw's defaults ran with: the cut-off, the decimation, and the dead band
/// when the selection kept one other than the rules'.
fn shown_setting(d: &Draw) -> String {
    let st = &d.run.identification.observation.experiments[0].settled;
    let db = d.run.identification.selection.as_ref().and_then(|s| s.candidates[s.chosen].dead_band_fraction).map_or(String::new(), |f| format!(", db {:.0} %", 100.0 * f));
    format!("{} Hz, /{}{db}", idim::base::format_sig(st.lowpass_cutoff, 4), st.decimate)
}

/// The defaults alone on the table's fresh draws (seeds `R..2R`), without the hand search:
/// a change of the rules or the selection re-measured in minutes, against the hand column of
/// a full table run with the same `--seeds`.
fn defaults_row(case: &Case, seeds: u64) {
    let fresh: Vec<Draw> = match (seeds..2 * seeds).map(|s| draw(case, s)).collect::<Result<Vec<_>, _>>() {
        Ok(d) => d,
        Err(e) => return println!("| {} | refused: {e} |", case.name),
    };
    let d = rms(&fresh.iter().map(Draw::defaults).collect::<Vec<_>>());
    let dv = rms(&fresh.iter().map(Draw::defaults_validation).collect::<Vec<_>>());
    println!("| {} | {} | {:.4} | {:.3} |", case.name, shown_setting(&fresh[0]), d, dv);
}

/// Every candidate of the selection on the table's fresh draws, one JSON line per draw: its
/// score, its held-back errors on each processing, and its true model error, so
/// that decision rules can be compared offline on the same draws.
fn dump(case: &Case, seeds: u64) {
    for s in seeds..2 * seeds {
        let Ok(d) = draw(case, s) else { continue };
        let Some(sel) = &d.run.identification.selection else { continue };
        let candidates: Vec<serde_json::Value> = sel
            .candidates
            .iter()
            .map(|c| {
                let truth = d.candidate_truth(c);
                serde_json::json!({"label": c.label(), "cutoff": c.lowpass_cutoff_hz[0], "decimate": c.decimate[0], "score": c.score, "held": c.held_out_pct, "truth": truth})
            })
            .collect();
        println!("{}", serde_json::json!({"case": case.name, "seed": s, "chosen": sel.chosen, "defaults": d.defaults(), "candidates": candidates}));
    }
}

/// The MuJoCo logs of `../shared/data/mujoco_iiwa14` (an arm simulated by another engine, its
/// own friction and armature): the defaults against the hand settings shipped there, by the
/// measured errors and the base parameters against the true model's.
fn mujoco() {
    let dir = cases::repo().join("../shared/data/mujoco_iiwa14");
    if !dir.exists() {
        println!("{} not found", dir.display());
        return;
    }
    let truth = idim::model::load_model(dir.join("iiwa14.urdf")).expect("the true iiwa14");
    println!("| log | setting | estimation error % | validation error % | median parameter error %, %σ < 10 in the hand run (n) | median parameter error %, all |");
    println!("|---|---|---|---|---|---|");
    for (log, default, hand) in [("est.csv (white noise)", "identify_default.toml", "identify_hand.toml"), ("est_quantized.csv", "identify_default_quantized.toml", "identify_hand_quantized.toml")] {
        let runs: Vec<IdentifyRun> = [hand, default].iter().map(|c| idim::identification::run(&IdentifyConfig::load(dir.join(c)).unwrap()).unwrap()).collect();
        let chi = runs[0].parameters.values_of(&truth);
        let well: Vec<usize> = (0..chi.len()).filter(|&i| chi[i].abs() > 1e-9 && runs[0].identification.solution.std_pct(i).is_some_and(|p| p < 10.0)).collect();
        let all: Vec<usize> = (0..chi.len()).filter(|&i| chi[i].abs() > 1e-9).collect();
        for (name, r) in [("hand", &runs[0]), ("defaults", &runs[1])] {
            let median = |set: &[usize]| {
                let mut e: Vec<f64> = set.iter().map(|&i| 100.0 * ((r.identification.values()[i] - chi[i]) / chi[i]).abs()).collect();
                e.sort_by(f64::total_cmp);
                e[e.len() / 2]
            };
            println!("| {log} | {name} | {:.3} | {:.3} | {:.2} ({}) | {:.2} |", r.identification.fit.relative_error_pct, r.validation.as_ref().unwrap().relative_error_pct, median(&well), well.len(), median(&all));
        }
    }
}

/// Variants of the rules on the same draws: the cut-off at `k` times the rules' decimation
/// filter (the rules' decimation), and the cut-off at the noise-limited band without
/// decimation; the model error of each (rms over the draws).
fn rule_variants(case: &Case, draws: &[Draw]) {
    let mut line = format!("{}:", case.name);
    let rules: Vec<(f64, usize, f64, f64)> = draws
        .iter()
        .map(|d| {
            let sel = d.run.identification.selection.as_ref().expect("a selection");
            let c = &sel.candidates[0];
            let st = &d.run.identification.observation.experiments[0].settled;
            (0.4 * case.rate / c.decimate[0] as f64, c.decimate[0], st.noise_limited_hz, st.excitation_hz)
        })
        .collect();
    for k in [1.0, 2.0, 3.0, 4.0] {
        let e = rms(&draws.iter().zip(&rules).map(|(d, (fd, r, _, b))| d.hand(&Hand { cutoff: (k * fd).max(8.0 * b).min(0.4 * case.rate), decimate: *r, hold: true, dead_band: 0.02 })).collect::<Vec<_>>());
        line += &format!(" fc={k}fd:{e:.4}");
    }
    for k in [1.0, 2.0] {
        let e = rms(&draws.iter().zip(&rules).map(|(d, (_, _, fnl, b))| d.hand(&Hand { cutoff: (k * fnl).max(2.0 * b).min(0.4 * case.rate), decimate: 1, hold: true, dead_band: 0.02 })).collect::<Vec<_>>());
        line += &format!(" fc={k}fn,r1:{e:.4}");
    }
    let sel = rms(&draws.iter().map(Draw::defaults).collect::<Vec<_>>());
    line += &format!(" selected:{sel:.4}");
    println!("{line}");
}
