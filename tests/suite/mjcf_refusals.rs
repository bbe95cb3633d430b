//! MJCF features idim does not model are refused by name, with the file and the line; the
//! details MuJoCo's compiler applies (units, classes, limits, bounds) are read as it reads them.

use idim::model::{load_model, Model};
use std::path::PathBuf;

/// A one-joint arm around `body` (the contents of a body named `b1`), written to a file.
fn arm(tag: &str, head: &str, body: &str, tail: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("idim-mjcf-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("arm.xml");
    let text = format!("<mujoco model=\"t\">\n{head}\n<worldbody>\n<body name=\"b1\" pos=\"0 0 0.1\">\n{body}\n</body>\n</worldbody>\n{tail}\n</mujoco>\n");
    std::fs::write(&path, text).unwrap();
    path
}

const JOINT: &str = "<joint name=\"j1\" axis=\"0 1 0\"/>";
const MASS: &str = "<inertial pos=\"0.1 0 0\" mass=\"1\" diaginertia=\"0.01 0.01 0.01\"/>";

fn refused(path: &PathBuf) -> String {
    let e = load_model(path).expect_err("refused").to_string();
    assert!(e.contains("arm.xml"), "the message names the file: {e}");
    e
}

fn read(path: &PathBuf) -> Model {
    load_model(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn joints_and_couplings_idim_does_not_model_are_refused_by_element_and_line() {
    let cases: Vec<(&str, PathBuf, &str)> = vec![
        ("ball", arm("ball", "", &format!("<joint name=\"j1\" type=\"ball\"/>{MASS}"), ""), "line 5: <joint name=\"j1\">: ball joints are not supported"),
        ("free", arm("free", "", &format!("<freejoint name=\"f\"/>{MASS}"), ""), "line 5: <freejoint name=\"f\">: free joints are not supported"),
        ("spring", arm("spring", "", &format!("<joint name=\"j1\" stiffness=\"3\"/>{MASS}"), ""), "line 5: <joint name=\"j1\">: stiffness makes the joint a spring"),
        ("mesh", arm("mesh", "", &format!("{JOINT}<geom type=\"mesh\" mesh=\"m\"/>"), ""), "line 5: <geom>: the body's inertia would come from a `mesh` geom"),
        ("shell", arm("shell", "", &format!("{JOINT}<geom type=\"box\" size=\"0.1 0.1 0.1\" shellinertia=\"true\"/>"), ""), "shellinertia=\"true\" is not supported"),
        ("equality", arm("equality", "", &format!("{JOINT}{MASS}"), "<equality>\n<joint joint1=\"j1\" joint2=\"j1\"/>\n</equality>"), "line 9: <joint>: <equality> elements couple joints"),
        ("tendon", arm("tendon", "", &format!("{JOINT}{MASS}"), "<tendon>\n<fixed name=\"t\"><joint joint=\"j1\" coef=\"1\"/></fixed>\n</tendon>"), "line 9: <fixed name=\"t\">: <tendon> elements couple joints"),
        ("class", arm("class", "", &format!("<joint name=\"j1\" class=\"nope\"/>{MASS}"), ""), "line 5: <joint name=\"j1\">: class `nope` is not defined"),
        ("triangle", arm("triangle", "", &format!("{JOINT}<inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"0.01 0.01 0.05\"/>"), ""), "break A + B >= C"),
        ("massless", arm("massless", "", JOINT, ""), "joint `j1` (body `b1`) moves no mass and has no armature"),
        ("range", arm("range", "<compiler autolimits=\"false\"/>", &format!("<joint name=\"j1\" range=\"-1 1\"/>{MASS}"), ""), "range is given but limited is not"),
        ("two orientations", arm("two", "", &format!("{JOINT}<geom type=\"sphere\" size=\"0.1\" quat=\"1 0 0 0\" euler=\"0 0 1\"/>"), ""), "quat, euler all give the orientation: give one"),
        ("fromto", arm("fromto", "", &format!("{JOINT}<geom type=\"capsule\" size=\"0.02\" fromto=\"0 0 0 0 0 0\"/>"), ""), "fromto: the two points coincide"),
        ("number", arm("number", "", &format!("<joint name=\"j1\" damping=\"fast\"/>{MASS}"), ""), "line 5: <joint name=\"j1\">: damping=\"fast\": `fast` is not a finite number"),
    ];
    for (what, path, expected) in cases {
        let e = refused(&path);
        assert!(e.contains(expected), "{what}: expected `{expected}` in: {e}");
    }
    let g = arm("gravcomp", "", &format!("{JOINT}{MASS}"), "");
    let text = std::fs::read_to_string(&g).unwrap().replace("<body name=\"b1\"", "<body name=\"b1\" gravcomp=\"1\"");
    std::fs::write(&g, text).unwrap();
    assert!(refused(&g).contains("line 4: <body name=\"b1\">: gravcomp"), "{}", refused(&g));
}

#[test]
fn files_that_are_not_mjcf_and_include_cycles_are_refused() {
    let dir = std::env::temp_dir().join(format!("idim-mjcf-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let e = load_model(write("robot.xml", "<robot name=\"r\"/>")).unwrap_err().to_string();
    assert!(e.contains("robot.xml") && e.contains("the root element is <robot>, an MJCF file's is <mujoco>"), "{e}");
    let e = load_model(write("broken.xml", "<mujoco><worldbody></mujoco>")).unwrap_err().to_string();
    assert!(e.contains("broken.xml") && e.contains("does not parse as XML"), "{e}");
    write("a.xml", "<mujoco><include file=\"b.xml\"/></mujoco>");
    write("b.xml", "<mujoco><include file=\"a.xml\"/></mujoco>");
    let e = load_model(dir.join("a.xml")).unwrap_err().to_string();
    assert!(e.contains("includes itself"), "{e}");
    let e = load_model(write("missing.xml", "<mujoco>\n<include file=\"nowhere.xml\"/></mujoco>")).unwrap_err().to_string();
    assert!(e.contains("missing.xml") && e.contains("line 2: <include>: cannot read the included file") && e.contains("nowhere.xml"), "{e}");
    let deep = format!("<mujoco><worldbody>{}{}</worldbody></mujoco>", "<body>".repeat(20_000), "</body>".repeat(20_000));
    let t = std::time::Instant::now();
    let e = load_model(write("deep.xml", &deep)).unwrap_err().to_string();
    assert!(e.contains("elements nest deeper than"), "{e}");
    assert!(t.elapsed().as_secs() < 5, "refused at once");
    let e = load_model(write("empty.xml", "<mujoco><worldbody><body><geom size=\"0.1\"/></body></worldbody></mujoco>")).unwrap_err().to_string();
    assert!(e.contains("no hinge or slide joint"), "{e}");
}

#[test]
fn degrees_ranges_references_and_bounds_are_read_as_mujoco_reads_them() {
    // Degrees by default: a hinge's range and ref; a slide's range stays in metres.
    let m = read(&arm("units", "", &format!("<joint name=\"j1\" range=\"-90 45\" ref=\"30\" actuatorfrcrange=\"-7 5\"/>{MASS}<body><joint name=\"s\" type=\"slide\" range=\"-0.2 0.3\"/>{MASS}</body>"), ""));
    let l = m.joint(0).limits;
    assert!((l.q_min + std::f64::consts::FRAC_PI_2).abs() < 1e-15 && (l.q_max - std::f64::consts::FRAC_PI_4).abs() < 1e-15, "{l:?}");
    assert_eq!(l.tau_max, 7.0);
    assert_eq!((m.joint(1).limits.q_min, m.joint(1).limits.q_max), (-0.2, 0.3));
    // ref = 30 degrees: at q = ref the body is where the file draws it (the inertial's x axis).
    let com = |m: &Model, q: f64| {
        let x = m.joint(0).placement.compose(&idim::spatial::Placement { rot: nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), q).into_inner(), pos: nalgebra::Vector3::zeros() });
        let p = &m.joint(0).params.0;
        x.rot * nalgebra::Vector3::new(p[6], p[7], p[8]) / p[9] + x.pos
    };
    let at_ref = com(&m, 30f64.to_radians());
    assert!((at_ref - nalgebra::Vector3::new(0.1, 0.0, 0.1)).norm() < 1e-15, "{at_ref}");
    // autolimits="false": a range without limited="true" is ignored when limited="false".
    let m = read(&arm("nolimit", "<compiler autolimits=\"false\" angle=\"radian\"/>", &format!("<joint name=\"j1\" range=\"-1 1\" limited=\"false\"/>{MASS}"), ""));
    assert!(m.joint(0).limits.q_min.is_infinite());
    // boundmass lifts a light body; balanceinertia evens principal inertias that break A + B >= C.
    let m = read(&arm("bounds", "<compiler boundmass=\"2\" balanceinertia=\"true\"/>", &format!("{JOINT}<inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"0.01 0.01 0.05\"/>"), ""));
    let p = &m.joint(0).params.0;
    assert_eq!(p[9], 2.0);
    let third = 0.07 / 3.0;
    for (k, v) in [(0, third), (3, third), (5, third)] {
        assert!((p[k] - v).abs() < 1e-15, "{k}: {} vs {v}", p[k]);
    }
    // <option><flag gravity="disable"/> and an explicit gravity.
    let m = read(&arm("gravity", "<option gravity=\"1 2 3\"><flag gravity=\"disable\"/></option>", &format!("{JOINT}{MASS}"), ""));
    assert_eq!(m.gravity, nalgebra::Vector3::zeros());
}

#[test]
fn a_chain_of_a_thousand_bodies_is_read_on_a_small_stack() {
    let mut text = String::from("<mujoco><compiler angle=\"radian\"/><worldbody>");
    for k in 0..1000 {
        text += &format!("<body pos=\"0 0 0.01\"><inertial pos=\"0 0 0\" mass=\"0.1\" diaginertia=\"1e-4 1e-4 1e-4\"/><joint name=\"j{k}\" axis=\"0 1 0\"/>");
    }
    text += &"</body>".repeat(1000);
    text += "</worldbody></mujoco>";
    // A test thread's stack (2 MiB), as Python's threads and a library caller's may be.
    let handle = std::thread::Builder::new().stack_size(2 << 20).spawn(move || idim::model::mjcf::model_from_mjcf_str(&text, std::path::Path::new(".")).map(|m| m.dof())).unwrap();
    assert_eq!(handle.join().unwrap().unwrap(), 1000);
}
