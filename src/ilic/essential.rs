//! The essential-parameter update ([GJJ] section V-E): only the parameters that the window
//! identifies well (`%sigma < %sigma_max`) go into the controller; the others keep their
//! values.

use super::WindowSolution;

/// The controller's parameters after a window's update, and which ones were updated.
#[derive(Debug, Clone, PartialEq)]
pub struct Essential {
    pub chi: Vec<f64>,
    pub updated: Vec<bool>,
}

/// Put the essential parameters of `sol` into `chi`, in order of increasing `%sigma`.
///
/// Mixing updated and kept inertial parameters can produce an unphysical model, so an update
/// is accepted only while `is_physical` holds for the resulting vector: all the essential
/// parameters at once when that is physical (one check), else one by one, skipping any whose
/// update would break it.
pub fn select_essential(chi: &[f64], sol: &WindowSolution, sigma_max: f64, mut is_physical: impl FnMut(&[f64]) -> bool) -> Essential {
    let p = chi.len();
    let mut order: Vec<usize> = (0..p).filter(|&i| sol.excited[i] && sol.std_pct[i].is_some_and(|s| s < sigma_max)).collect();
    order.sort_by(|&a, &b| sol.std_pct[a].unwrap().total_cmp(&sol.std_pct[b].unwrap()));
    let mut updated = vec![false; p];
    let mut all = chi.to_vec();
    for &i in &order {
        all[i] = sol.values[i];
    }
    if is_physical(&all) {
        for &i in &order {
            updated[i] = true;
        }
        return Essential { chi: all, updated };
    }
    let mut out = chi.to_vec();
    for i in order {
        let previous = out[i];
        out[i] = sol.values[i];
        if is_physical(&out) {
            updated[i] = true;
        } else {
            out[i] = previous;
        }
    }
    Essential { chi: out, updated }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solution(values: &[f64], std_pct: &[Option<f64>]) -> WindowSolution {
        WindowSolution { values: values.to_vec(), std_pct: std_pct.to_vec(), excited: std_pct.iter().map(|s| s.is_some()).collect(), torque_error_rel: 0.0, factor: nalgebra::DMatrix::zeros(0, 0) }
    }

    #[test]
    fn only_parameters_below_sigma_max_are_updated() {
        let sol = solution(&[10.0, 20.0, 30.0], &[Some(1.0), Some(20.0), None]);
        let e = select_essential(&[1.0, 2.0, 3.0], &sol, 15.0, |_| true);
        assert_eq!(e.chi, [10.0, 2.0, 3.0]);
        assert_eq!(e.updated, [true, false, false]);
    }

    #[test]
    fn an_update_that_would_be_unphysical_is_skipped_and_the_rest_applied_by_increasing_sigma() {
        // Physical while the second entry stays below 5: its update (to 8) is skipped.
        let sol = solution(&[4.0, 8.0, 6.0], &[Some(3.0), Some(1.0), Some(2.0)]);
        let mut checked = Vec::new();
        let e = select_essential(&[1.0, 2.0, 3.0], &sol, 15.0, |chi| {
            checked.push(chi.to_vec());
            chi[1] < 5.0
        });
        assert_eq!(e.chi, [4.0, 2.0, 6.0]);
        assert_eq!(e.updated, [true, false, true]);
        // All at once first, then by increasing %sigma: entry 1, entry 2, entry 0.
        assert_eq!(checked, vec![vec![4.0, 8.0, 6.0], vec![1.0, 8.0, 3.0], vec![1.0, 2.0, 6.0], vec![4.0, 2.0, 6.0]]);
    }
}
