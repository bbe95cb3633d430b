//! Inputs a hostile user would try (from a campaign of 634 bad inputs and 14 000 mutated
//! files): each must end with exit code 1 and a message naming the setting, within bounded
//! time and memory, never a panic, never a NaN in a successful result.

use crate::common::*;
use std::time::Instant;

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("idim-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn file(name: &str, text: &str) -> String {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Run the CLI and expect a clean refusal naming `needle`, within `seconds`.
fn refused(args: &[&str], needle: &str, seconds: f64) {
    let start = Instant::now();
    let (code, out, err) = idim_cli(args);
    let took = start.elapsed().as_secs_f64();
    assert_eq!(code, 1, "{args:?}: expected a refusal, got {code}: {out}{err}");
    assert!(err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
    assert!(took < seconds, "{args:?}: {took:.1} s");
}

fn scenario(replacements: &[(&str, &str)]) -> String {
    let mut s = std::fs::read_to_string(example("emps/ilic.toml")).unwrap().replace("\"paper-plant.toml\"", &format!("\"{}\"", example("emps/paper-plant.toml").display()));
    for (a, b) in replacements {
        assert!(s.contains(a), "{a}");
        s = s.replacen(a, b, 1);
    }
    s
}

#[test]
fn scenario_settings_that_cannot_finish_or_make_no_sense_are_refused() {
    let cases: &[(&[(&str, &str)], &str)] = &[
        (&[("duration = 105.4", "duration = 1e9")], "duration"),
        (&[("rate = 1000.0", "rate = 1e9")], "rate"),
        (&[("substeps = 2", "substeps = 1000000000")], "substeps"),
        (&[("duration = 105.4", "duration = 1.0"), ("rate = 1000.0", "rate = 0.001")], "not one controller period"),
        (&[("duration = 105.4", "duration = 105.4\nhold_after = nan")], "hold_after"),
        (&[("duration = 105.4", "duration = 105.4\nlimit_margin = -1.0")], "limit_margin"),
        (&[("t_obs = 6.2", "t_obs = inf")], "ilic.t_obs"),
        (&[("t_obs = 6.2", "t_obs = 1e9")], "ilic.t_obs"),
        (&[("[ilic]", "[ilic]\nupdate_rate = -1.0")], "ilic.update_rate"),
        (&[("[ilic]", "[ilic]\nupdate_rate = nan")], "ilic.update_rate"),
        (&[("sigma_max = 15.0", "sigma_max = nan")], "ilic.sigma_max"),
        (&[("keep_every = 0.05", "keep_every = 0.0")], "ilic.keep_every"),
    ];
    for (i, (rep, needle)) in cases.iter().enumerate() {
        let p = file(&format!("scenario{i}.toml"), &scenario(rep));
        refused(&["ilic", &p], needle, 10.0);
    }
    // Sensors: a negative or NaN saturation used to panic in f64::clamp.
    for (i, v) in ["-3.0", "nan"].iter().enumerate() {
        let text = std::fs::read_to_string(example("emps/twin.toml")).unwrap().replace("saturation = [10.0]", &format!("saturation = [{v}]"));
        let p = dir().join(format!("sat{i}.toml"));
        std::fs::write(&p, text).unwrap();
        std::fs::copy(example("emps/DATA_EMPS.mat"), dir().join("DATA_EMPS.mat")).ok();
        std::fs::copy(example("emps/model.toml"), dir().join("model.toml")).ok();
        refused(&["simulate", &p.display().to_string()], "sensors.saturation", 10.0);
    }
    let fourier = format!("plant = \"{}\"\n[trajectory]\nkind = \"fourier\"\nperiod = 10.0\nharmonics = 9223372036854775807\n[controller]\nkind = \"ctc\"\n", example("planar2/model.toml").display());
    refused(&["simulate", &file("harmonics.toml", &fourier)], "trajectory.harmonics", 10.0);
    let plant = file("impossible.toml", "name = \"bad\"\n[[joint]]\ntype = \"revolute\"\n[joint.params]\nXX = 0.01\nYY = 0.01\nZZ = 0.05\nM = 1.0\n");
    let sc = format!("plant = \"{plant}\"\nduration = 1.0\n[trajectory]\nkind = \"fourier\"\nperiod = 1.0\n[controller]\nkind = \"ctc\"\ninitial = \"true\"\n");
    refused(&["simulate", &file("impossible-sc.toml", &sc)], "not physically consistent", 10.0);
}

#[test]
fn model_files_that_overflow_or_ask_for_absurd_memory_are_refused_or_finish() {
    // Overflowing limits used to panic (a random range over -1e308..1e308): now they work.
    let m = file("limits.toml", "name = \"l\"\n[[joint]]\ntype = \"revolute\"\n[joint.limits]\nq_min = -1e308\nq_max = 1e308\n[joint.params]\nZZ = 1.0\n");
    let (code, _, err) = idim_cli(&["model", "show", &m]);
    assert_eq!(code, 0, "{err}");
    refused(&["model", "show", &file("gravity.toml", "name = \"g\"\ngravity = [0.0, 0.0, -9.81, 1.0]\n[[joint]]\ntype = \"revolute\"\n")], "gravity", 5.0);
    let many = |n: usize| (0..n).fold("name = \"many\"\n".to_string(), |s, _| s + "[[joint]]\ntype = \"revolute\"\nd = 0.1\n[joint.params]\nXX = 0.01\nYY = 0.01\nZZ = 0.01\nMX = 0.1\nM = 1.0\n");
    refused(&["model", "show", &file("j5000.toml", &many(5000))], "1000 joints", 10.0);
    // 500 joints: refused within 20 s (with the estimate), not 3.2 GB later.
    refused(&["model", "show", &file("j500.toml", &many(500))], "180 joints", 20.0);
    // 200 joints took 16-20 s: refused at once, with the estimate.
    refused(&["model", "show", &file("j200.toml", &many(200))], "about 180 joints", 2.0);
    // 100 joints: the base parameters in a couple of seconds (they took 14 s).
    let start = Instant::now();
    let (code, out, err) = idim_cli(&["model", "show", &file("j100.toml", &many(100))]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rank b ="));
    eprintln!("100 joints: {:.2} s", start.elapsed().as_secs_f64());
}

#[test]
fn identify_settings_that_overflow_or_leave_nothing_are_refused() {
    let emps = example("emps").display().to_string();
    let base = format!("model = \"{emps}/model.toml\"\ndata = \"{emps}/DATA_EMPS.mat\"\n[columns]\nq = [\"qm\"]\ntau = [\"vir\"]\n[gains]\ntau = [\"gtau\"]\n[processing]\n");
    refused(&["identify", &file("drop.toml", &(base.clone() + "drop_start = 18446744073709551615\ndrop_end = 18446744073709551615\n"))], "nothing left", 10.0);
    // A torque that is zero everywhere: the relative error is undefined, not "NaN %".
    let t: Vec<String> = (0..3000).map(|k| format!("{},{},0", k as f64 * 1e-3, (k as f64 * 3e-3).sin() * 0.1)).collect();
    let csv = file("zero.csv", &(String::from("t,q1,tau1\n") + &t.join("\n") + "\n"));
    let text = format!("model = \"{emps}/model.toml\"\ndata = \"{csv}\"\n");
    refused(&["identify", &file("zero.toml", &text)], "torque is zero", 10.0);
    // The config file is named in setting errors.
    refused(&["identify", &file("named.toml", &(base + "decimate = 0\n"))], "named.toml", 5.0);
}

#[test]
fn predict_refuses_a_state_whose_torque_overflows() {
    // Finite in the file, infinite in the dynamics: refused with the row, not printed as inf.
    let rows: Vec<String> = (0..5).map(|k| format!("{},0.1,0.2,{},0.0,0.0,0.0", k as f64 * 1e-3, if k == 3 { "1e200" } else { "0.5" })).collect();
    let traj = file("overflow.csv", &(String::from("t,q1,q2,qd1,qd2,qdd1,qdd2\n") + &rows.join("\n") + "\n"));
    refused(&["predict", "planar2", &traj], "row 5 (t = 0.003)", 5.0);
    refused(&["predict", "planar2", &traj, "--json"], "overflows", 5.0);
}

/// A MAT v5 file of real double column vectors (uncompressed), for crafted cases.
fn mat_file(vars: &[(&str, &[f64])]) -> Vec<u8> {
    let mut out = vec![b' '; 128];
    out[..19].copy_from_slice(b"MATLAB 5.0 MAT-file");
    out[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
    out[126..128].copy_from_slice(b"IM");
    for (name, data) in vars {
        let mut body = Vec::new();
        let tag = |b: &mut Vec<u8>, kind: u32, len: usize| {
            b.extend(kind.to_le_bytes());
            b.extend((len as u32).to_le_bytes());
        };
        tag(&mut body, 6, 8);
        body.extend(6u32.to_le_bytes());
        body.extend(0u32.to_le_bytes());
        tag(&mut body, 5, 8);
        body.extend((data.len() as i32).to_le_bytes());
        body.extend(1i32.to_le_bytes());
        tag(&mut body, 1, name.len());
        body.extend(name.as_bytes());
        body.resize(body.len().div_ceil(8) * 8, 0);
        tag(&mut body, 9, data.len() * 8);
        for v in *data {
            body.extend(v.to_le_bytes());
        }
        tag(&mut out, 14, body.len());
        out.extend(body);
    }
    out
}

#[test]
fn mat_files_with_duplicate_names_wrong_shapes_or_a_decompression_bomb_are_refused() {
    use idim::io::MatFile;
    let t: Vec<f64> = (0..10).map(|k| k as f64).collect();
    let e = MatFile::parse(&mat_file(&[("t", &t), ("t", &t)]), "dup.mat").unwrap_err().to_string();
    assert!(e.contains("two variables are named `t`"), "{e}");
    // A variable of the wrong length is named as such, not as missing.
    std::fs::write(dir().join("shape.mat"), mat_file(&[("t", &t), ("q1", &t), ("tau1", &t[..4])])).unwrap();
    let e = idim::identification::Log::read(&dir().join("shape.mat"), &Default::default(), &Default::default(), 1, false).unwrap_err().to_string();
    assert!(e.contains("variable `tau1` is 4x1") && e.contains("expected a vector of 10 samples"), "{e}");
    // Escape sequences in a name are printed escaped.
    let e = MatFile::parse(&mat_file(&[("t", &t), ("\u{1b}[31mx", &t)]), "esc.mat").unwrap().var("y").unwrap_err().to_string();
    assert!(!e.contains('\u{1b}') && e.contains("\\u{1b}"), "{e}");
    // A compressed element inflating past the bound (1 GiB) is refused.
    let mut bomb = mat_file(&[]);
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..(1025) {
        std::io::Write::write_all(&mut z, &zeros).unwrap();
    }
    let packed = z.finish().unwrap();
    bomb.extend(15u32.to_le_bytes());
    bomb.extend((packed.len() as u32).to_le_bytes());
    bomb.extend(packed);
    let e = MatFile::parse(&bomb, "bomb.mat").unwrap_err().to_string();
    assert!(e.contains("inflates past 1024 MB"), "{e}");
}

#[test]
fn outputs_are_checked_before_the_work() {
    // Each of these failed only after the whole identification or simulation.
    let cfg = example("tx40/identify-real.toml").display().to_string();
    let scenario = example("planar2/scenario.toml").display().to_string();
    refused(&["identify", &cfg, "--plot", "out.jpg"], "use a .png or .svg file name", 5.0);
    refused(&["identify", &cfg, "--write-model", "out.obj"], "use a .toml, .urdf or .xml (MJCF) file name", 5.0);
    refused(&["identify", &cfg, "--write-model", "out.xml"], "has a transmission (coupled motors), which MJCF joints cannot hold", 1.0);
    refused(&["identify", &cfg, "--json", "/nonexistent/dir/out.json"], "the folder /nonexistent/dir does not exist", 5.0);
    refused(&["identify", &example("emps/identify.toml").display().to_string(), "--write-model", "out.urdf"], "only a model read from a URDF can be written as URDF", 5.0);
    refused(&["simulate", &scenario, "--plot", "out.jpg"], "use a .png or .svg file name", 5.0);
    refused(&["simulate", &scenario, "-o", "/nonexistent/dir/log.csv"], "the folder /nonexistent/dir does not exist", 5.0);
}

#[test]
fn settings_refused_after_loading_name_their_file() {
    // A config whose known parameter and a scenario whose controller's initial value name
    // nothing in the model: refused once the model is built, and the file is named.
    let emps = example("emps").display().to_string();
    let cfg = file("known-m9.toml", &format!("model = \"{emps}/model.toml\"\ndata = \"{emps}/DATA_EMPS.mat\"\n[columns]\nq = [\"qm\"]\ntau = [\"vir\"]\n[gains]\ntau = [\"gtau\"]\n[known]\nM9 = 1.0\n"));
    refused(&["identify", &cfg], "known-m9.toml", 10.0);
    let sc = file("initial.toml", &scenario(&[("initial = ", "initial = { NOPE1 = 1.0 }\n# ")]));
    refused(&["simulate", &sc], "initial.toml", 10.0);
    refused(&["ilic", &sc], "initial.toml", 10.0);
}

#[test]
fn deeply_nested_xml_is_refused_with_the_limit_in_linear_time() {
    // urdf-rs's reader recursed per level: 20 000 levels overflowed the stack (an abort) and
    // the cost grew quadratically.
    for levels in [101usize, 20_000, 100_000] {
        let text = String::from("<robot name=\"r\"><link name=\"a\"/>") + &"<foo>".repeat(levels) + &"</foo>".repeat(levels) + "</robot>";
        let p = file(&format!("nest{levels}.urdf"), &text);
        refused(&["model", "show", &p], "nest deeper than 100 levels", 5.0);
    }
    // A robot's own nesting (6 levels under <robot>) loads.
    let ok = "<robot name=\"r\"><link name=\"a\"><visual><geometry><box size=\"1 1 1\"/></geometry></visual></link><link name=\"b\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\
              <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
    let (code, _, err) = idim_cli(&["model", "show", &file("shallow.urdf", ok)]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn files_of_gigabytes_nul_bytes_and_endless_lines_are_refused_without_reading_them_whole() {
    // A sparse file: its size on disk is nothing, its holes read as NUL bytes.
    let sparse = |name: &str, len: u64| {
        let p = dir().join(name);
        std::fs::File::create(&p).unwrap().set_len(len).unwrap();
        p.display().to_string()
    };
    let csv = sparse("sparse.csv", 8 << 30);
    refused(&["predict", "planar2", &csv], "the most idim reads as a log", 5.0);
    let small = sparse("holes.csv", 64 << 20);
    refused(&["predict", "planar2", &small], "NUL byte", 5.0);
    refused(&["model", "show", &sparse("sparse.toml", 1 << 30)], "more than 256 MiB", 5.0);
    refused(&["model", "show", &sparse("holes.urdf", 1 << 20)], "NUL byte", 5.0);
    // Devices that never end.
    if std::path::Path::new("/dev/zero").exists() {
        refused(&["predict", "planar2", "/dev/zero"], "NUL byte", 5.0);
        refused(&["model", "show", "/dev/zero"], "NUL byte", 5.0);
    }
    // One line of 8 MiB without a newline.
    let long = file("long.csv", &"1".repeat(8 << 20));
    refused(&["predict", "planar2", &long], "a line longer than 4 MiB", 5.0);
}
