use idim::ilic::*;
use idim::simulation::Scenario;
fn main() {
    let text = std::fs::read_to_string("examples/emps/ilic.toml").unwrap().replace("paper-plant.toml", "examples/emps/paper-plant.toml")
        .replace("duration = 105.4", "duration = 31.0\nhold_after = 18.6\nlimit_margin = 1000.0").replace("[[event]]\nt = 60.0\njoint = 1\nmass = 10.0\n", "");
    let s = Scenario::from_toml_str(&text).unwrap();
    let r = run_ilic(&s, None).unwrap();
    println!("failures {:?}", r.failures);
    for w in &r.windows {
        println!("k={} chi {:?} est {:?} %s {:?} upd {:?} track {:.2e}", w.k, w.chi.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>(), w.estimate.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>(), w.std_pct.iter().map(|p| p.map(|v| format!("{v:.1}"))).collect::<Vec<_>>(), w.updated, w.tracking_error_rel);
    }
}
