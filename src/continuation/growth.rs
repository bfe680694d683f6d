//! The paper's two strategies, as the order in which the obstacles grow: all together
//! ([`simultaneous`]) or one at a time, largest first ([`sequential`], in [`sequential_order`]).
use crate::model::Model;

use super::outcome::Failure;
use super::parameters::Parameters;
use super::runner::Runner;

/// The order in which the sequential strategy grows the obstacles: a selection sort by
/// decreasing largest semi-axis that swaps the largest remaining obstacle into place.
pub fn sequential_order(model: &Model) -> Vec<usize> {
    let mut order: Vec<usize> = (0..model.obstacles.len()).collect();
    let size = |i: usize| model.obstacles[i].largest_axis();
    for p in 0..order.len() {
        let mut best = p;
        for q in p + 1..order.len() {
            if size(order[q]) > size(order[best]) {
                best = q;
            }
        }
        order.swap(p, best);
    }
    order
}

/// The paper's first strategy: all obstacles grow together, `n = 0..max N_i`.
pub(super) fn simultaneous(r: &mut Runner) -> Result<(), Failure> {
    let p = r.cx.model.obstacles.len();
    let sigma_of = |ns: &[u32], i: usize, n: u32| Some((f64::from(n) / f64::from(ns[i])).min(1.0));
    let mut k = vec![r.cx.settings.initial_k; p];
    let mut n: u32 = 0;
    loop {
        let mut params = Parameters {
            sigma: (0..p).map(|i| sigma_of(&r.n_steps, i, n)).collect(),
            k: k.clone(),
        };
        r.solve(&params, n, None)?;
        for i in 0..p {
            r.adapt(i, n, &mut params, &sigma_of, None)?;
        }
        k = params.k;
        let big_n = r.n_steps.iter().copied().max().unwrap_or(0);
        if n >= big_n {
            return Ok(());
        }
        n += 1;
    }
}

/// The paper's second strategy: one obstacle at a time, in [`sequential_order`]; those
/// already grown stay at full size, the later ones absent.
pub(super) fn sequential(r: &mut Runner) -> Result<(), Failure> {
    let p = r.cx.model.obstacles.len();
    let order = sequential_order(r.cx.model);
    if p == 0 {
        let params = r.current_params.clone();
        return r.solve(&params, 0, None);
    }
    let mut k = vec![r.cx.settings.initial_k; p];
    for (pos, &i) in order.iter().enumerate() {
        let done: Vec<usize> = order[..pos].to_vec();
        let sigma_of = move |ns: &[u32], j: usize, n: u32| {
            if j == i {
                Some((f64::from(n) / f64::from(ns[j])).min(1.0))
            } else if done.contains(&j) {
                Some(1.0)
            } else {
                None
            }
        };
        let mut n: u32 = 0;
        while n <= r.n_steps[i] {
            let mut params = Parameters {
                sigma: (0..p).map(|j| sigma_of(&r.n_steps, j, n)).collect(),
                k: k.clone(),
            };
            r.solve(&params, n, Some(i))?;
            r.adapt(i, n, &mut params, &sigma_of, Some(i))?;
            k = params.k;
            n += 1;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuation::tests::model;

    #[test]
    fn sequential_order_is_a_selection_sort_by_largest_axis() {
        // Example 1: three unit circles, then the 2.25 × 1.5 ellipse. The selection sort swaps
        // the ellipse into place 0, which moves circle 0 to the end: (3, 1, 2, 0).
        let m = model(&[
            (2.2, 1.8, 1.0, 1.0),
            (3.8, 4.2, 1.0, 1.0),
            (6.2, 3.8, 1.0, 1.0),
            (7.4, 7.8, 2.25, 1.5),
        ]);
        assert_eq!(sequential_order(&m), vec![3, 1, 2, 0]);
        let m = model(&[
            (2.0, 1.0, 0.5, 0.5),
            (5.0, 6.0, 1.0, 2.0),
            (8.0, 7.0, 1.5, 1.0),
        ]);
        assert_eq!(sequential_order(&m), vec![1, 2, 0]);
    }
}
