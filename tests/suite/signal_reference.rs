//! Filter designs, filtfilt and decimate against SciPy configured to MATLAB's behaviour
//! (vectors generated once by tools/gen_signal_reference.py).

use crate::common::*;
use idim::signal::*;

fn scale(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// 1e-10 of the signal scale, except for the 8th-order Chebyshev filter of `decimate` at
/// cut-offs below 0.1 (r >= 8): in transfer-function form its coefficients (of order 70)
/// sum to 1e-6, so its steady state and its DF2T states carry round-off of about 1e-8 of
/// the signal in any implementation (SciPy, MATLAB and idim each differ at that level;
/// numpy's pairwise sum and a plain loop already disagree on its DC gain at 1e-9).
fn tolerance(wn: f64) -> f64 {
    if wn < 0.1 { 5e-8 } else { 1e-10 }
}

fn design(d: &serde_json::Value) -> TransferFunction {
    let order = d["order"].as_u64().unwrap() as usize;
    let wn = d["wn"].as_f64().unwrap();
    match d["kind"].as_str().unwrap() {
        "butter" => butter(order, wn).unwrap(),
        _ => cheby1(order, d["rp"].as_f64().unwrap(), wn).unwrap(),
    }
}

#[test]
fn designs_match_scipy() {
    let r = json(data("signal/reference.json"));
    for d in r["designs"].as_array().unwrap() {
        let tf = design(d);
        let (b, a) = (vec_of(&d["b"]), vec_of(&d["a"]));
        assert!(max_diff(&tf.b, &b) <= 1e-10 * scale(&b), "{d:?}: b {:?}", tf.b);
        assert!(max_diff(&tf.a, &a) <= 1e-10 * scale(&a), "{d:?}: a {:?}", tf.a);
    }
}

#[test]
fn filtfilt_matches_matlab_via_scipy() {
    let r = json(data("signal/reference.json"));
    let x = vec_of(&r["x"]);
    for f in r["filtfilt"].as_array().unwrap() {
        let y = filtfilt(&design(f), &x, Padding::Matlab).unwrap();
        let yr = vec_of(&f["y"]);
        let e = max_diff(&y, &yr) / scale(&x);
        eprintln!("filtfilt {} order {} wn {}: {e:e}", f["kind"], f["order"], f["wn"]);
        assert!(e <= tolerance(f["wn"].as_f64().unwrap()), "{}: {e:e}", f["kind"]);
    }
}

/// Stock SciPy filtfilt solves for its initial state by LU, which for the decimation filter
/// is ill-conditioned (about 1e10): it differs from the exact steady state by about 1e-8 of
/// the signal scale, and MATLAB (another LAPACK) by a similar, different amount.
#[test]
fn filtfilt_is_within_lapack_round_off_of_stock_scipy() {
    let r = json(data("signal/reference.json"));
    let x = vec_of(&r["x"]);
    for f in r["stock_filtfilt"].as_array().unwrap() {
        let y = filtfilt(&design(f), &x, Padding::Matlab).unwrap();
        let e = max_diff(&y, &vec_of(&f["y"])) / scale(&x);
        assert!(e <= 5e-8, "{}: {e:e}", f["kind"]);
    }
}

#[test]
fn decimate_matches_matlab_via_scipy() {
    let r = json(data("signal/reference.json"));
    let x = vec_of(&r["x"]);
    for d in r["decimate"].as_array().unwrap() {
        let (f, n) = (d["r"].as_u64().unwrap() as usize, d["n"].as_u64().unwrap() as usize);
        let y = decimate(&x[..n], f, Padding::Matlab, DecimateOffset::Matlab).unwrap();
        let yr = vec_of(&d["y"]);
        let e = max_diff(&y, &yr) / scale(&x);
        eprintln!("decimate r={f} n={n}: {e:e}");
        assert!(e <= tolerance(0.8 / f as f64), "r={f} n={n}: {e:e}");
    }
}

#[test]
fn designs_have_the_specified_response() {
    // Butterworth: -3 dB at the cut-off; Chebyshev I: gain 10^(-rp/20) at the edge.
    let tf = butter(4, 0.2).unwrap();
    assert!((tf.magnitude(0.2) - 0.5f64.sqrt()).abs() < 1e-12);
    assert!((tf.magnitude(0.0) - 1.0).abs() < 1e-12);
    let tf = cheby1(8, 0.05, 0.08).unwrap();
    assert!((tf.magnitude(0.08) - 10f64.powf(-0.05 / 20.0)).abs() < 1e-9);
    assert!(tf.magnitude(0.2) < 1e-3);
}

#[test]
fn short_signals_and_bad_settings_are_errors() {
    let tf = butter(4, 0.2).unwrap();
    let e = filtfilt(&tf, &[1.0; 12], Padding::Matlab).unwrap_err().to_string();
    assert!(e.contains("more than 12 samples"), "{e}");
    assert!(butter(4, 1.2).unwrap_err().to_string().contains("cut-off"));
    assert!(cheby1(8, -1.0, 0.1).unwrap_err().to_string().contains("ripple"));
}

#[test]
fn batched_filtering_is_identical_to_one_signal_at_a_time() {
    let r = json(data("signal/reference.json"));
    let x = vec_of(&r["x"]);
    let shifted: Vec<Vec<f64>> = (0..6).map(|s| x.iter().map(|v| v * (1.0 + s as f64) - s as f64).collect()).collect();
    let refs: Vec<&[f64]> = shifted.iter().map(|v| v.as_slice()).collect();
    for tf in [butter(4, 0.2).unwrap(), cheby1(8, 0.05, 0.08).unwrap(), butter(3, 0.1).unwrap()] {
        let many = filtfilt_many(&tf, &refs, Padding::Matlab).unwrap();
        for (one, m) in refs.iter().zip(&many) {
            assert_eq!(&filtfilt(&tf, one, Padding::Matlab).unwrap(), m);
        }
    }
    let many = decimate_many(&refs, 10, Padding::Matlab, DecimateOffset::Matlab).unwrap();
    assert_eq!(many[3], decimate(refs[3], 10, Padding::Matlab, DecimateOffset::Matlab).unwrap());
}

/// A dead band applied at the decimation's input: the samples a mask marks are filtered as
/// zeros, the same bits as decimating copies with those samples set to zero, on one thread
/// or two, through the transfer function (r = 10) and the sections (r = 38), at the edges
/// (the padding reflects the masked values) and without decimation (r = 1).
#[test]
fn masked_samples_decimate_as_zeros_bit_for_bit() {
    let r = json(data("signal/reference.json"));
    let x = vec_of(&r["x"]);
    let signals: Vec<Vec<f64>> = (0..19).map(|s| x.iter().map(|v| v * (1.0 + s as f64) - s as f64).collect()).collect();
    let refs: Vec<&[f64]> = signals.iter().map(|v| v.as_slice()).collect();
    // Every third signal unmasked; the others at rest on a band of samples and at both ends.
    let masks: Vec<Vec<bool>> = (0..19).map(|s| (0..x.len()).map(|k| k < 3 + s || k + 2 >= x.len() || (k / 40) % 3 == s % 3).collect()).collect();
    let zero: Vec<Option<&[bool]>> = (0..19).map(|s| (s % 3 != 0).then(|| masks[s].as_slice())).collect();
    let zeroed: Vec<Vec<f64>> = signals.iter().zip(&zero).map(|(v, z)| v.iter().enumerate().map(|(k, &a)| if z.is_some_and(|z| z[k]) { 0.0 } else { a }).collect()).collect();
    let zrefs: Vec<&[f64]> = zeroed.iter().map(|v| v.as_slice()).collect();
    for factor in [1, 10, 38] {
        for threads in [1, 2] {
            let masked = decimate_many_zeroed_on(&refs, &zero, factor, Padding::Matlab, DecimateOffset::Matlab, threads).unwrap();
            let copies = decimate_many_on(&zrefs, factor, Padding::Matlab, DecimateOffset::Matlab, threads).unwrap();
            for (a, b) in masked.iter().zip(&copies) {
                assert!(a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits()) && a.len() == b.len(), "r = {factor}, {threads} threads");
            }
            // And the masks matter: an unmasked decimation differs where they act.
            let plain = decimate_many_on(&refs, factor, Padding::Matlab, DecimateOffset::Matlab, threads).unwrap();
            assert_ne!(plain[1], masked[1]);
            assert_eq!(plain[0], masked[0]);
        }
    }
    let short = [Some(&masks[0][..10])];
    let e = decimate_many_zeroed_on(&refs[..1], &short, 10, Padding::Matlab, DecimateOffset::Matlab, 1).unwrap_err().to_string();
    assert!(e.contains("as long as it"), "{e}");
}
