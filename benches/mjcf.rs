//! Reading an MJCF model against parsing its XML (roxmltree's `Document::parse` of the text,
//! and for a model with an `<include>` the included file read from disk and parsed too: the
//! baseline, measured in the same run): the Franka-style arm of the tests (fullinertia, classes), the
//! arm whose inertias come from geoms (with an <include>), and a generated 100-joint chain
//! with visual geoms, sites and actuators around each body as Menagerie files have them.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn chain(n: usize) -> String {
    let mut s = String::from("<mujoco model=\"chain\">\n<compiler angle=\"radian\"/>\n<default><default class=\"arm\"><joint axis=\"0 1 0\" armature=\"0.1\" damping=\"1\" range=\"-3 3\"/><geom type=\"capsule\" size=\"0.03\" contype=\"0\" conaffinity=\"0\" group=\"2\"/></default></default>\n<worldbody>\n");
    for k in 0..n {
        s += &format!("<body name=\"b{k}\" pos=\"0 0 0.1\" quat=\"0.99 0.1 0.05 0\" childclass=\"arm\">\n<inertial pos=\"0.01 0 0.05\" mass=\"1.{k}\" diaginertia=\"0.01 0.012 0.005\" quat=\"1 0 0 0.1\"/>\n<joint name=\"j{k}\"/>\n<geom fromto=\"0 0 0 0 0 0.1\" rgba=\"0.5 0.5 0.5 1\"/>\n<site name=\"s{k}\" pos=\"0 0 0.05\"/>\n");
    }
    s += &"</body>\n".repeat(n);
    s += "</worldbody>\n<actuator>\n";
    for k in 0..n {
        s += &format!("<motor name=\"m{k}\" joint=\"j{k}\" gear=\"1\"/>\n");
    }
    s + "</actuator>\n</mujoco>\n"
}

fn bench(c: &mut Criterion) {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/mjcf"));
    let read = |n: &str| std::fs::read_to_string(dir.join(n)).unwrap();
    // Each model's text and the files it includes (the baseline reads and parses them all).
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("panda_style", read("panda_style.xml"), vec![]),
        ("geom_arm", read("geom_arm.xml"), vec!["geom_arm_defaults.xml"]),
        ("chain100", chain(100), vec![]),
    ];
    for (name, text, included) in &cases {
        let mut g = c.benchmark_group(format!("mjcf_{name}"));
        let parse = |t: &str| roxmltree::Document::parse(black_box(t)).unwrap().root().children().count();
        g.bench_function("xml_parse_baseline", |b| b.iter(|| black_box(parse(text) + included.iter().map(|f| parse(&read(f))).sum::<usize>())));
        g.bench_function("read_model", |b| b.iter(|| black_box(idim::model::mjcf::model_from_mjcf_str(black_box(text), dir).unwrap().dof())));
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
