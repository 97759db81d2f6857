//! Convergence metrics of a Monte Carlo study (Santos–Cunha eqs. 61-62).

/// Trapezoidal integral of samples `y` on a uniform grid of step `h`.
pub fn trapezoid(y: impl IntoIterator<Item = f64>, h: f64) -> f64 {
    let mut it = y.into_iter();
    let Some(first) = it.next() else { return 0.0 };
    let (mut sum, mut last) = (0.5 * first, first);
    for v in it {
        sum += v;
        last = v;
    }
    h * (sum - 0.5 * last)
}

/// `delta(n) = sqrt((1/n) sum_{k<=n} I_k)` for n = 1..=len, where `I_k = int |y_k(t)|^2 dt`
/// is realization k's integral (eqs. 61-62), realizations taken in index order.
pub fn running_rms(integrals: &[f64]) -> Vec<f64> {
    let mut acc = 0.0;
    integrals
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            acc += v;
            (acc / (i + 1) as f64).sqrt()
        })
        .collect()
}

/// The smallest n after which `delta` stays within `rel_tol` of its final value, if any.
pub fn settled_at(delta: &[f64], rel_tol: f64) -> Option<usize> {
    let last = *delta.last()?;
    let mut n = delta.len();
    for (i, &d) in delta.iter().enumerate().rev() {
        if ((d - last) / last).abs() > rel_tol {
            break;
        }
        n = i + 1;
    }
    Some(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_is_exact_for_linear() {
        // int_0^1 (2t + 1) dt = 2
        let h = 0.01;
        let v = trapezoid((0..=100).map(|i| 2.0 * i as f64 * h + 1.0), h);
        assert!((v - 2.0).abs() < 1e-12);
    }

    #[test]
    fn running_rms_and_settling() {
        let d = running_rms(&[4.0, 4.0, 1.0, 1.0]);
        assert_eq!(d[0], 2.0);
        assert!((d[3] - 2.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(settled_at(&[5.0, 1.0, 1.001, 1.0], 0.01), Some(2));
    }
}
