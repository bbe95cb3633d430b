//! Bad URDFs, transmissions and two-file logs: a clear error naming the file and the element
//! or key, exit code 1, never a panic.

use crate::common::*;

fn tmp(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("idim-rr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const LINK: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn urdf(joints: &str, links: &str) -> String {
    format!(r#"<robot name="r"><link name="base"/>{links}{joints}</robot>"#)
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}</joint>"#)
}

#[test]
fn bad_urdfs_are_refused_by_name() {
    let l1 = format!(r#"<link name="l1">{LINK}</link>"#);
    let l2 = format!(r#"<link name="l2">{LINK}</link>"#);
    let cases = [
        ("unparsable.urdf", "<robot name=\"r\"><link name=\"a\">".to_string(), "does not parse"),
        ("noinertial.urdf", urdf(&joint("j1", "revolute", "base", "l1", ""), r#"<link name="l1"/>"#), "no <inertial>"),
        ("twice.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + &joint("j1", "revolute", "l1", "l2", "")), &(l1.clone() + &l2)), "joint `j1` twice"),
        ("axis.urdf", urdf(&joint("j1", "revolute", "base", "l1", "").replace("0 0 1", "0 0 0"), &l1), "zero length"),
        ("drivenan.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + r#"<idim_drive joint="j1" Ia="NaN"/>"#), &l1), "Ia=\"NaN\" is not a finite number"),
        ("driveinf.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + r#"<idim_drive joint="j1" OFF="inf"/>"#), &l1), "OFF=\"inf\" is not a finite number"),
        ("ratioinf.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + r#"<idim_transmission ratio="1e400"/>"#), &l1), "`1e400` is not a finite number"),
        ("axisnan.urdf", urdf(&joint("j1", "revolute", "base", "l1", "").replace("0 0 1", "0 NaN 1"), &l1), "is not finite"),
        ("mimic.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + &joint("j2", "revolute", "l1", "l2", r#"<mimic joint="j1"/>"#)), &(l1.clone() + &l2)), "joint `j2`: mimic"),
        ("floating.urdf", urdf(&joint("j1", "floating", "base", "l1", ""), &l1), "joint `j1`: Floating"),
        ("loop.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + &joint("j2", "revolute", "base", "l1", "")), &l1), "closed loops"),
        ("nolink.urdf", urdf(&joint("j1", "revolute", "base", "lx", ""), &l1), "child link `lx`"),
        // Graphs that are not trees (these hung): a joint from a link to itself, and links
        // joined in a cycle of fixed joints apart from the tree.
        ("selfloop.urdf", urdf(&(joint("j1", "revolute", "base", "l1", "") + &joint("f", "fixed", "l2", "l2", "")), &(l1.clone() + &l2)), "joint `f`: its parent and child are the same link `l2`"),
        (
            "cycle.urdf",
            urdf(&(joint("j1", "revolute", "base", "l1", "") + &joint("f1", "fixed", "l2", "l3", "") + &joint("f2", "fixed", "l3", "l2", "")), &(l1.clone() + &l2 + &l2.replace("l2", "l3"))),
            "links `l2`, `l3` are joined in a cycle apart from the tree of the root link `base`",
        ),
    ];
    for (name, text, needle) in cases {
        let p = tmp(name, &text);
        let (code, _, err) = idim_cli(&["model", "show", &p]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(needle) && err.contains(name) && !err.contains("panicked"), "{name}: {err}");
    }
}

#[test]
fn a_long_chain_of_fixed_links_is_merged_into_its_joint() {
    // 20 000 fixed links of 1 kg each carried by one revolute joint, 1 mm apart along x: the
    // merge walks each link once (it walked every chain to its joint: quadratic, 20 s here).
    let k = 20_000;
    let mut joints = joint("j1", "revolute", "base", "c0", "");
    let mut links = format!(r#"<link name="c0">{LINK}</link>"#);
    for i in 1..=k {
        joints += &format!(r#"<joint name="f{i}" type="fixed"><parent link="c{}"/><child link="c{i}"/><origin xyz="0.001 0 0"/></joint>"#, i - 1);
        links += &format!(r#"<link name="c{i}">{LINK}</link>"#);
    }
    let m = idim::model::urdf::model_from_urdf_str(&urdf(&joints, &links)).unwrap();
    let p = &m.joint(0).params.0;
    let (mass, mx) = (p[idim::model::params::idx::M], p[idim::model::params::idx::MX]);
    assert!((mass - (k + 1) as f64).abs() < 1e-9, "mass {mass}");
    // MX = sum of m x = 0.001 (1 + ... + k) kg m.
    let expected = 0.001 * (k * (k + 1) / 2) as f64;
    assert!((mx - expected).abs() < 1e-9 * expected, "MX {mx} against {expected}");
}

#[test]
fn bad_transmissions_and_two_file_logs_are_refused_by_name() {
    let d = example("tx40").display().to_string();
    let base = format!(
        "model = \"{d}/tx40.urdf\"\n[[data]]\npositions = \"{d}/real/pos_read_data.csv\"\ntorques = \"{d}/real/curr_data.csv\"\nrate = 5000.0\n[columns]\nq = [\"Joint_1\", \"Joint_2\", \"Joint_3\", \"Joint_4\", \"Joint_5\", \"Joint_6\"]\ntau = [\"Joint_1\", \"Joint_2\", \"Joint_3\", \"Joint_4\", \"Joint_5\", \"Joint_6\"]\n"
    );
    let short = tmp("short.csv", "Joint_1,Joint_2,Joint_3,Joint_4,Joint_5,Joint_6\n1,2,3,4,5,6\n1,2,3,4,5,6\n1,2,3,4,5,6\n");
    let timed = tmp("timed.csv", &(0..200).fold("t,q1,tau1\n".to_string(), |s, k| s + &format!("{},{},{}\n", k as f64 * 0.002, (k as f64 * 0.01).sin(), 1.0)));
    let emps = example("emps/model.toml").display().to_string();
    // Positions and torques in two timed files half a second apart; a two-joint log read
    // with a one-joint model (both were accepted with exit 0).
    let pos = tmp("pos_t.csv", &(0..200).fold("t,q1\n".to_string(), |s, k| s + &format!("{},{}\n", k as f64 * 0.002, (k as f64 * 0.01).sin())));
    let late = tmp("tau_late.csv", &(0..200).fold("t,tau1\n".to_string(), |s, k| s + &format!("{},{}\n", 0.5 + k as f64 * 0.002, 1.0)));
    let two = tmp("two.csv", &(0..200).fold("t,q1,q2,tau1,tau2\n".to_string(), |s, k| s + &format!("{},{},{},1,1\n", k as f64 * 0.002, (k as f64 * 0.01).sin(), (k as f64 * 0.02).cos())));
    let cases = [
        ("paired.toml", format!("model = \"{emps}\"\n[[data]]\npositions = \"{pos}\"\ntorques = \"{late}\"\n"), "disagrees with the positions' by 0.5"),
        ("twojoints.toml", format!("model = \"{emps}\"\ndata = \"{two}\"\n"), "has a column `q2` but the model has 1 joint"),
        ("range.toml", base.clone() + "[transmission]\nratio = [32.0, 32.0, 45.0, -48.0, 45.0, 32.0]\ncoupling = [[7, 5, 32.0]]\ndata_side = \"motor\"\n", "transmission.coupling[0]"),
        ("singular.toml", base.clone() + "[transmission]\nratio = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\ncoupling = [[6, 5, 1.0], [5, 6, 1.0]]\n", "singular"),
        ("count.toml", base.clone() + "[transmission]\nratio = [32.0, 32.0]\n", "2 joints in the transmission"),
        ("noratio.toml", base.clone() + "[transmission]\ndata_side = \"motor\"\n", "needs a transmission"),
        ("rows.toml", base.replace(&format!("{d}/real/curr_data.csv"), &short), "must be sampled together"),
        ("rate.toml", format!("model = \"{emps}\"\n[[data]]\nfile = \"{timed}\"\nrate = 1000.0\n"), "disagrees with its time column"),
        ("both.toml", format!("model = \"{emps}\"\n[[data]]\nfile = \"{timed}\"\npositions = \"{timed}\"\n"), "data[0]"),
        ("badrate.toml", format!("model = \"{emps}\"\n[[data]]\nfile = \"{timed}\"\nrate = -5.0\n"), "data[0].rate"),
        ("known.toml", format!("model = \"{emps}\"\ndata = \"{timed}\"\n[known]\nM7 = 1.0\n"), "known.M7"),
        ("joint.toml", format!("model = \"{emps}\"\ndata = \"{timed}\"\n[[estimation.joint]]\njoint = 3\nIa = false\n"), "estimation.joint"),
    ];
    for (name, text, needle) in cases {
        let p = tmp(name, &text);
        let (code, _, err) = idim_cli(&["identify", &p]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{name}: {err}");
    }
}

#[test]
fn drive_terms_and_known_parameters_shape_the_parameter_set() {
    use idim::parameters::{DriveOverride, FrictionModel, ParameterModel, ParameterSpec};
    let model = idim::model::load_model(example("tx40/model.toml")).unwrap();
    let full = ParameterModel::new(&model, FrictionModel::Symmetric, true).unwrap();
    // No rotor inertias (link-side torque sensors): no Ia column is identified or regrouped.
    let mut spec = ParameterSpec::new(FrictionModel::Symmetric, true);
    spec.drive.ia = false;
    let no_ia = ParameterModel::with_spec(&model, &spec, &Default::default()).unwrap();
    assert!(no_ia.names.iter().all(|n| !n.starts_with("Ia")) && no_ia.rigid.expressions.iter().all(|e| !e.contains("Ia")), "{:?}", no_ia.names);
    assert!(full.names.iter().any(|n| n == "Ia3"));
    // Per joint: joint 2 without Coulomb friction nor offset.
    spec.joints = vec![DriveOverride { joint: 2, fc: Some(false), off: Some(false), ..Default::default() }];
    let pm = ParameterModel::with_spec(&model, &spec, &Default::default()).unwrap();
    assert!(!pm.names.iter().any(|n| n == "Fc2" || n == "OFF2") && pm.names.iter().any(|n| n == "Fc3"));
    // Known: the mass of link 6 (a payload of known mass) is not identified nor regrouped.
    let mut spec = ParameterSpec::new(FrictionModel::Symmetric, true);
    spec.known = vec![("M6".into(), 0.2), ("Fv1".into(), 7.9)];
    let known = ParameterModel::with_spec(&model, &spec, &Default::default()).unwrap();
    assert!(!known.names.iter().any(|n| n == "Fv1") && known.rigid.expressions.iter().all(|e| !e.contains("M6")));
    assert_eq!(known.len(), full.len() - 1);
}

#[test]
fn an_axis_of_huge_components_is_normalised_not_refused() {
    let l1 = format!(r#"<link name="l1">{LINK}</link>"#);
    let big = idim::model::urdf::model_from_urdf_str(&urdf(&joint("j1", "revolute", "base", "l1", "").replace("0 0 1", "0 1e200 0"), &l1)).unwrap();
    let unit = idim::model::urdf::model_from_urdf_str(&urdf(&joint("j1", "revolute", "base", "l1", "").replace("0 0 1", "0 1 0"), &l1)).unwrap();
    assert_eq!(big.standard_parameters(), unit.standard_parameters());
    let (q, z) = ([0.3], [0.0]);
    let (mut a, mut b) = ([0.0], [0.0]);
    idim::dynamics::rnea(&big, &mut idim::dynamics::Data::new(&big), &q, &z, &[1.0], idim::dynamics::Coulomb::Sign, &mut a);
    idim::dynamics::rnea(&unit, &mut idim::dynamics::Data::new(&unit), &q, &z, &[1.0], idim::dynamics::Coulomb::Sign, &mut b);
    assert_eq!(a, b);
}
