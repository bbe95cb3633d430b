//! A log whose full-rate series exceed `processing.series_memory_mib` is processed in blocks
//! of time (each block's series computed twice): the observation and the identified values
//! have the same bits as with the series whole, on the real TX40 log (5 kHz, coupled wrist,
//! transfer-function decimation) and on a simulated 6-joint log with a known parameter, an
//! estimated torque delay and the second-order-section decimation filter.

use idim::identification::{run, IdentifyConfig, IdentifyRun};
use std::path::Path;

fn with_budget(example: &str, edit: impl Fn(&str) -> String, mib: usize) -> IdentifyRun {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(example);
    let text = edit(&std::fs::read_to_string(&path).unwrap());
    let mut cfg = IdentifyConfig::parse(&text, path.parent().unwrap()).unwrap();
    cfg.options.processing.series_memory_mib = mib;
    run(&cfg).unwrap()
}

fn assert_same_bits(a: &IdentifyRun, b: &IdentifyRun, what: &str) {
    let (oa, ob) = (&a.identification.observation, &b.identification.observation);
    let (wa, wb) = (oa.w.dense().unwrap(), ob.w.dense().unwrap());
    assert_eq!(wa.shape(), wb.shape(), "{what}");
    assert!(wa.iter().zip(wb.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "{what}: W differs");
    assert!(oa.y.iter().zip(ob.y.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "{what}: Y differs");
    assert_eq!(oa.used, ob.used, "{what}: dead band");
    let (va, vb) = (a.identification.values(), b.identification.values());
    assert!(va.iter().zip(vb).all(|(x, y)| x.to_bits() == y.to_bits()), "{what}: {va:?} vs {vb:?}");
}

#[test]
fn the_real_tx40_log_in_blocks_gives_the_same_bits() {
    let keep = |t: &str| t.to_string();
    let whole = with_budget("examples/tx40/identify-real.toml", keep, 4096);
    // 45 000 rows of ~180 series: 65 MB against a 1 MiB budget, blocks of ~170 samples.
    let blocks = with_budget("examples/tx40/identify-real.toml", keep, 1);
    assert_same_bits(&whole, &blocks, "tx40 real");
}

#[test]
fn known_parameters_a_torque_delay_and_section_filters_in_blocks_give_the_same_bits() {
    let edit = |t: &str| {
        t.replace("decimate = 20 ", "decimate = 25 ").replace("[processing]\n", "[processing]\ntorque_delay = \"auto\"\n") + "\n[known]\nM6 = 0.9\n"
    };
    assert!(edit("decimate = 20 ").contains("25"));
    let whole = with_budget("examples/seed3_dof6/identify.toml", edit, 4096);
    let blocks = with_budget("examples/seed3_dof6/identify.toml", edit, 1);
    assert!(whole.identification.delay.is_some());
    assert!(whole.identification.names.iter().all(|n| n != "M6"));
    assert_same_bits(&whole, &blocks, "seed3 dof6");
}

#[test]
fn a_zero_series_budget_is_refused_with_its_key() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/seed3_dof6/identify.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("[processing]\n", "[processing]\nseries_memory_mib = 0\n");
    let e = IdentifyConfig::parse(&text, path.parent().unwrap()).unwrap_err().to_string();
    assert!(e.contains("processing.series_memory_mib") && e.contains("expected 1"), "{e}");
}
