//! Fault-tolerant, constrained control allocation: the wrench `[F; T_b]` from rotor thrusts
//! that respect each rotor's range and its (possibly reduced or lost) effectiveness.
//!
//! Rotor `i` gives the thrust `e_i u_i`, where `u_i = k_f,i omega_i^2` is the thrust it would
//! give healthy (N, within `[0, u_max,i]`, `u_max,i = k_f,i omegabar_max^2`) and `e_i in [0, 1]`
//! its effectiveness (1 healthy, 0 lost: off or stuck). The wrench is `A u` with
//! `A = Gamma diag(e)` (Gamma of Santos–Cunha eq. 6). The allocation solves
//!
//! `min_u |A u - w|^2   subject to   0 <= u_i <= u_max,i   (u_i = 0 for a lost rotor)`,
//!
//! so the requested wrench `w` is met exactly when it is attainable, and the error is least
//! when it is not. When the minimum-norm solution `A^+ w` (eq. 44 with the effective matrix)
//! already lies in the box, it is the answer (the healthy paper loop's allocation, unchanged).
//! Otherwise a bounded-variable least-squares active set (Stark & Parker 1995, "Bounded-variable
//! least-squares: an algorithm and applications", the two-sided form of Lawson & Hanson's NNLS)
//! starts from the clipped minimum-norm solution: on the free rotors it solves the least-squares
//! problem with the bound rotors held (minimum norm, by the pseudo-inverse), steps towards that
//! solution as far as the box allows (fixing the rotor that hits its bound), and, once the free
//! solution is inside the box, releases the bound rotor whose gradient `A^T (A u - w)` points
//! into the box, until none does (the Karush–Kuhn–Tucker conditions). Each step does not
//! increase `|A u - w|`, so the result is never worse than clipping the unconstrained solution.

use crate::allocation::{allocate_min_norm, rotor_commands};
use crate::{AllocationError, Mat4x6, MinNormAllocator, Vec6};
use airship_math::{MAX_LANES, Real, lane, lanes_from_fn, mask_from_fn};
use nalgebra::{Matrix4x6, Matrix6x4, Vector3, Vector4, Vector6};

/// Largest number of active-set iterations (each frees or fixes one rotor; a handful suffice for
/// six rotors, the cap only guards against cycling at round-off).
const MAX_ITERATIONS: usize = 64;

/// The constrained allocator of one vehicle with its current effectiveness per rotor.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultTolerantAllocator {
    effectiveness: [f64; 6],
    thrust_max_n: [f64; 6],
    /// Effective matrix `A = Gamma diag(e)`.
    a: Mat4x6,
    /// Its pseudo-inverse (minimum-norm least squares).
    pinv: Matrix6x4<f64>,
    /// For each set of free rotors (bit `i`: rotor `i` free), the pseudo-inverse of `A` with
    /// the other columns zeroed: what the active set solves with, computed once per fault
    /// rather than at every control sample.
    free_pinv: Box<[Matrix6x4<f64>; 64]>,
}

/// An allocation: the healthy-equivalent thrusts `u` (N; the rotor speed command is
/// `sqrt(u_i / k_f,i)`) and how far the wrench they give is from the request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    /// `u_i = k_f,i omega_i^2`, N, within `[0, u_max,i]` (0 for a lost rotor).
    pub thrusts_n: Vec6,
    /// `A u - w`: thrust error (N), then torque error (N m, body frame).
    pub residual: Vector4<f64>,
    /// True if the minimum-norm solution left the box (some rotor at a bound).
    pub constrained: bool,
}

impl FaultTolerantAllocator {
    /// The allocator of a healthy vehicle: `gamma` (eq. 6) and each rotor's largest thrust
    /// `u_max,i = k_f,i omegabar_max^2`, N (positive).
    pub fn try_new(gamma: &Mat4x6, thrust_max_n: [f64; 6]) -> Result<Self, AllocationError> {
        Self::with_effectiveness(gamma, thrust_max_n, [1.0; 6])
    }

    /// The allocator with the given effectiveness per rotor (each in `[0, 1]`; 0 for a lost
    /// rotor). Refused when the remaining rotors cannot produce four independent wrench
    /// components (rank < 4: e.g. three rotors lost).
    pub fn with_effectiveness(gamma: &Mat4x6, thrust_max_n: [f64; 6], effectiveness: [f64; 6]) -> Result<Self, AllocationError> {
        if effectiveness.iter().any(|e| !(0.0..=1.0).contains(e)) || thrust_max_n.iter().any(|u| !(u.is_finite() && *u > 0.0)) {
            return Err(AllocationError::BadRotorRange);
        }
        let a = effective_matrix(gamma, &effectiveness);
        // rank 4 to within round-off: Gamma Gamma^T of a rank-3 matrix may still invert numerically
        let sv = a.singular_values();
        if sv.min().is_nan() || sv.min() <= 1e-9 * sv.max() {
            return Err(AllocationError::RankDeficient);
        }
        let pinv = *MinNormAllocator::try_new(&a)?.pseudo_inverse();
        let free_pinv = Box::new(std::array::from_fn(|mask| pseudo_inverse(&free_columns(&a, mask))));
        Ok(FaultTolerantAllocator { effectiveness, thrust_max_n, a, pinv, free_pinv })
    }

    /// The effectiveness per rotor.
    pub fn effectiveness(&self) -> [f64; 6] {
        self.effectiveness
    }

    /// The effective allocation matrix `Gamma diag(e)`.
    pub fn effective_matrix(&self) -> &Mat4x6 {
        &self.a
    }

    /// The largest healthy-equivalent thrust per rotor, N.
    pub fn thrust_max_n(&self) -> [f64; 6] {
        self.thrust_max_n
    }

    /// The allocation of the wrench `w = [F; T_b]` (N, N m; body frame), see the module.
    pub fn allocate(&self, wrench: &Vector4<f64>) -> Allocation {
        let lost = |i: usize| self.effectiveness[i] == 0.0;
        let mut u = self.pinv * wrench;
        for i in (0..6).filter(|&i| lost(i)) {
            u[i] = 0.0;
        }
        let inside = (0..6).all(|i| lost(i) || (0.0..=self.thrust_max_n[i]).contains(&u[i]));
        if inside {
            return Allocation { thrusts_n: u, residual: self.a * u - wrench, constrained: false };
        }
        let u = self.bounded_least_squares(wrench, u);
        Allocation { thrusts_n: u, residual: self.a * u - wrench, constrained: true }
    }

    /// The active-set iterations from the minimum-norm solution `u0` (see the module).
    fn bounded_least_squares(&self, w: &Vector4<f64>, u0: Vec6) -> Vec6 {
        #[derive(Clone, Copy, PartialEq)]
        enum State {
            Free,
            Lower,
            Upper,
            Lost,
        }
        let hi = self.thrust_max_n;
        let mut state = [State::Free; 6];
        let mut u = u0;
        for i in 0..6 {
            if self.effectiveness[i] == 0.0 {
                state[i] = State::Lost;
                u[i] = 0.0;
            } else if u[i] <= 0.0 {
                state[i] = State::Lower;
                u[i] = 0.0;
            } else if u[i] >= hi[i] {
                state[i] = State::Upper;
                u[i] = hi[i];
            }
        }
        let scale = self.a.norm() * (w.norm() + self.a.norm() * hi.iter().fold(0.0f64, |m, x| m.max(*x)));
        let tol = 1e-13 * scale.max(f64::MIN_POSITIVE);
        for _ in 0..MAX_ITERATIONS {
            // least squares on the free rotors, the others held
            let free: [bool; 6] = std::array::from_fn(|i| state[i] == State::Free);
            let mask = (0..6).filter(|&i| free[i]).fold(0, |m, i| m | (1 << i));
            let held: Vec6 = Vec6::from_fn(|i, _| if free[i] { 0.0 } else { u[i] });
            let r = w - self.a * held;
            let z = self.free_pinv[mask] * r;
            // the free solution inside the box?
            let mut alpha = 1.0;
            let mut hit = None;
            for i in (0..6).filter(|&i| free[i]) {
                let (zi, ui) = (z[i], u[i]);
                let bound = if zi < 0.0 {
                    Some((0.0, State::Lower))
                } else if zi > hi[i] {
                    Some((hi[i], State::Upper))
                } else {
                    None
                };
                if let Some((b, s)) = bound {
                    let step = if zi == ui { 0.0 } else { ((b - ui) / (zi - ui)).clamp(0.0, 1.0) };
                    if step < alpha || hit.is_none() {
                        alpha = step.min(alpha);
                        hit = Some((i, b, s));
                    }
                }
            }
            for i in (0..6).filter(|&i| free[i]) {
                u[i] += alpha * (z[i] - u[i]);
            }
            if let Some((i, b, s)) = hit {
                u[i] = b;
                state[i] = s;
                continue;
            }
            // Karush–Kuhn–Tucker: release the bound rotor whose gradient points into the box
            let g = self.a.transpose() * (self.a * u - w);
            let release = (0..6)
                .filter_map(|i| match state[i] {
                    State::Lower if g[i] < -tol => Some((i, -g[i])),
                    State::Upper if g[i] > tol => Some((i, g[i])),
                    _ => None,
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match release {
                Some((i, _)) => state[i] = State::Free,
                None => break,
            }
        }
        u
    }
}

/// The constrained allocators of a law's lanes: lane `l` holds one once a rotor fault is known
/// in that lane's flight (each lane of a batch may have its own faults, or none), and none while
/// every rotor of that lane is believed healthy. For `T = f64` only lane 0 is used.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaneAllocators {
    /// Bit `l` set: lane `l` has an allocator.
    known: u8,
    per_lane: [Option<FaultTolerantAllocator>; MAX_LANES],
}

impl LaneAllocators {
    /// No fault known in any lane.
    pub fn none() -> Self {
        LaneAllocators::default()
    }
    /// True if some lane knows of a fault.
    #[inline(always)]
    pub fn any(&self) -> bool {
        self.known != 0
    }
    /// Lane `l`'s allocator, if a fault is known there.
    pub fn lane(&self, l: usize) -> Option<&FaultTolerantAllocator> {
        self.per_lane.get(l)?.as_ref()
    }
    /// Each lane of the bit mask `lanes` learns of a fault: its allocator becomes
    /// `reallocate(its allocator so far)`, unless that is `None` (the lane keeps what it had).
    pub fn learn(&mut self, lanes: u64, reallocate: impl Fn(Option<&FaultTolerantAllocator>) -> Option<FaultTolerantAllocator>) {
        for l in (0..MAX_LANES).filter(|l| lanes & (1 << l) != 0) {
            if let Some(a) = reallocate(self.lane(l)) {
                self.set(l, a);
            }
        }
    }
    /// Sets lane `l`'s allocator (`l < MAX_LANES`; ignored otherwise).
    fn set(&mut self, l: usize, a: FaultTolerantAllocator) {
        if let Some(slot) = self.per_lane.get_mut(l) {
            *slot = Some(a);
            self.known |= 1 << l;
        }
    }
}

/// Rotor speed commands (rad/s) for the wrench `(thrust_n, torque_b_nm)` in every lane, and
/// whether some rotor is at a bound: in a lane where every rotor is believed healthy, eq. (44)
/// with `pinv` and [`rotor_commands`] (the paper's allocation, bit for bit); in a lane where a
/// fault is known (`fault_tolerant`), that lane's constrained allocation, then
/// `omegabar_i = sqrt(u_i / k_f,i)`.
#[inline(always)]
pub fn allocate_rotor_commands<T: Real>(
    pinv: &Matrix6x4<T>,
    fault_tolerant: &LaneAllocators,
    thrust_n: T,
    torque_b_nm: &Vector3<T>,
    thrust_coeff: &[f64; 6],
    speed_max_rad_s: f64,
) -> (Vector6<T>, T::SimdBool) {
    if fault_tolerant.any() {
        allocate_lanes(pinv, fault_tolerant, thrust_n, torque_b_nm, thrust_coeff, speed_max_rad_s)
    } else {
        rotor_commands(&allocate_min_norm(pinv, thrust_n, torque_b_nm), thrust_coeff, speed_max_rad_s)
    }
}

/// [`allocate_rotor_commands`] once some lane knows of a fault, lane by lane: that lane's
/// [`FaultTolerantAllocator::allocate`], or eq. (44) on the lane's own `pinv` (the operations of
/// the lane-wise product, so the same bits). Out of line: only faulty flights call it.
#[inline(never)]
fn allocate_lanes<T: Real>(
    pinv: &Matrix6x4<T>,
    fault_tolerant: &LaneAllocators,
    thrust_n: T,
    torque_b_nm: &Vector3<T>,
    thrust_coeff: &[f64; 6],
    speed_max_rad_s: f64,
) -> (Vector6<T>, T::SimdBool) {
    let mut thrusts = [Vec6::zeros(); MAX_LANES];
    let mut constrained = [false; MAX_LANES];
    for l in 0..T::LANES {
        let torque = Vector3::new(lane(torque_b_nm.x, l), lane(torque_b_nm.y, l), lane(torque_b_nm.z, l));
        match fault_tolerant.lane(l) {
            Some(a) => {
                let alloc = a.allocate(&Vector4::new(lane(thrust_n, l), torque.x, torque.y, torque.z));
                (thrusts[l], constrained[l]) = (alloc.thrusts_n, alloc.constrained);
            }
            None => {
                let pinv_l = Matrix6x4::<f64>::from_fn(|r, c| lane(pinv[(r, c)], l));
                thrusts[l] = allocate_min_norm(&pinv_l, lane(thrust_n, l), &torque);
            }
        }
    }
    let u: Vector6<T> = Vector6::from_fn(|r, _| lanes_from_fn(|l| thrusts[l][r]));
    let (w, clamped) = rotor_commands(&u, thrust_coeff, speed_max_rad_s);
    (w, clamped | mask_from_fn::<T>(|l| constrained[l]))
}

/// `Gamma diag(e)`: column `i` scaled by rotor `i`'s effectiveness.
pub fn effective_matrix(gamma: &Mat4x6, effectiveness: &[f64; 6]) -> Mat4x6 {
    let mut a = *gamma;
    for (i, e) in effectiveness.iter().enumerate() {
        a.column_mut(i).scale_mut(*e);
    }
    a
}

/// `a` with the columns of the rotors not in `mask` (bit `i`: rotor `i`) zeroed.
fn free_columns(a: &Mat4x6, mask: usize) -> Mat4x6 {
    let mut f = Matrix4x6::zeros();
    for i in (0..6).filter(|&i| mask & (1 << i) != 0) {
        f.set_column(i, &a.column(i));
    }
    f
}

/// Minimum-norm least-squares inverse of a 4x6 matrix of any rank: `A^T (A A^T)^-1` when `A`
/// has full row rank (well conditioned: the usual case, four or more free rotors), otherwise
/// by its singular value decomposition (singular values below `1e-12` of the largest dropped).
fn pseudo_inverse(a: &Mat4x6) -> Matrix6x4<f64> {
    let aat = a * a.transpose();
    let columns = (0..6).filter(|&j| a.column(j).iter().any(|x| *x != 0.0)).count();
    if let (true, Some(inv)) = (columns >= 4, aat.try_inverse()) {
        // accept the normal equations only when they are well conditioned (1-norm estimate)
        let norm1 = |m: &nalgebra::Matrix4<f64>| (0..4).map(|j| m.column(j).abs().sum()).fold(0.0, f64::max);
        if norm1(&aat) * norm1(&inv) < 1e8 {
            return a.transpose() * inv;
        }
    }
    if columns < 4 {
        // full column rank (the usual case with fewer than four free rotors): (A^T A)^-1 A^T,
        // with the held rotors' empty columns made independent by a unit diagonal
        let mut ata = a.transpose() * a;
        for j in (0..6).filter(|&j| a.column(j).iter().all(|x| *x == 0.0)) {
            ata[(j, j)] = 1.0;
        }
        if let Some(ch) = ata.cholesky() {
            let inv = ch.inverse();
            let norm1 = |m: &nalgebra::Matrix6<f64>| (0..6).map(|j| m.column(j).abs().sum()).fold(0.0, f64::max);
            if norm1(&ata) * norm1(&inv) < 1e8 {
                return inv * a.transpose();
            }
        }
    }
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    if smax == 0.0 {
        return Matrix6x4::zeros();
    }
    svd.pseudo_inverse(1e-12 * smax).unwrap_or_else(|_| Matrix6x4::zeros())
}

/// How far the hover wrench is from the edge of what a vehicle can produce.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoverMargins {
    /// Hover (thrust `hover_thrust_n`, zero torque) is attainable.
    pub hover_attainable: bool,
    /// Largest torque about each body axis, in each sense (`[+x, -x, +y, -y, +z, -z]`), N m,
    /// that can be produced while keeping the hover thrust and zero torque on the other axes
    /// (0 when hover is not attainable or that sense is not).
    pub torque_nm: [f64; 6],
}

impl HoverMargins {
    /// The smallest of the six torque margins, N m: zero when some torque sense is lost.
    pub fn least_nm(&self) -> f64 {
        self.torque_nm.iter().fold(f64::INFINITY, |m, x| m.min(*x))
    }
}

/// The hover margins of `alloc` (its effectiveness included) at the thrust `hover_thrust_n`
/// (`m g - F^b`, N): for each body axis and sense, the largest torque attainable with the hover
/// thrust and no torque on the other axes, by bisection on the attainability of the wrench
/// (residual of the constrained allocation below `1e-9` of the wrench), to `1e-9` relative.
pub fn hover_margins(alloc: &FaultTolerantAllocator, hover_thrust_n: f64) -> HoverMargins {
    let attainable = |w: &Vector4<f64>| alloc.allocate(w).residual.norm() <= 1e-9 * w.norm().max(1.0);
    let hover = Vector4::new(hover_thrust_n, 0.0, 0.0, 0.0);
    if !attainable(&hover) {
        return HoverMargins { hover_attainable: false, torque_nm: [0.0; 6] };
    }
    // an upper bound on any torque: every rotor at full thrust times its largest row entry
    let reach: f64 = (0..6).map(|i| alloc.thrust_max_n[i] * alloc.a.column(i).rows(1, 3).abs().max()).sum();
    let mut torque_nm = [0.0; 6];
    for (k, t) in torque_nm.iter_mut().enumerate() {
        let mut d = Vector4::zeros();
        d[1 + k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
        let (mut lo, mut hi) = (0.0, reach.max(1e-12));
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if attainable(&(hover + d * mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-9 * hi.max(1e-12) {
                break;
            }
        }
        *t = lo;
    }
    HoverMargins { hover_attainable: true, torque_nm }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::allocation_matrix;
    use rand::{RngExt, SeedableRng};

    /// The paper vehicle: arm 1 m, eq. 6 with the paper's `k_tau / k_f`, and
    /// `u_max = k_f omegabar_max^2` (docs/model.md's table).
    fn paper() -> (Mat4x6, [f64; 6]) {
        let (kf, kt, wmax) = (1.2838e-5, 3.0811e-7, 906.66);
        (allocation_matrix(1.0, kt / kf), [kf * wmax * wmax; 6])
    }

    fn without(rotor: usize, e: f64) -> [f64; 6] {
        let mut eff = [1.0; 6];
        eff[rotor] = e;
        eff
    }

    /// Any wrench made by thrusts inside the box of the remaining rotors is met to 1e-9.
    #[test]
    fn every_attainable_wrench_is_met_after_any_single_loss() {
        let (g, umax) = paper();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for rotor in 0..6 {
            for e in [0.0, 0.4] {
                let alloc = FaultTolerantAllocator::with_effectiveness(&g, umax, without(rotor, e)).unwrap();
                let mut constrained = 0;
                for _ in 0..2000 {
                    // random thrusts, often at or near the bounds (where the active set works)
                    let u = Vec6::from_fn(|i, _| {
                        if i == rotor && e == 0.0 {
                            return 0.0;
                        }
                        match rng.random_range(0..4) {
                            0 => 0.0,
                            1 => umax[i],
                            _ => rng.random_range(0.0..umax[i]),
                        }
                    });
                    let w = alloc.effective_matrix() * u;
                    let a = alloc.allocate(&w);
                    constrained += a.constrained as usize;
                    assert!(a.residual.norm() <= 1e-9 * w.norm(), "rotor {} e {e}: residual {:e} for {w:?}", rotor + 1, a.residual.norm());
                    assert!((0..6).all(|i| (0.0..=umax[i]).contains(&a.thrusts_n[i])), "{:?}", a.thrusts_n);
                    if e == 0.0 {
                        assert_eq!(a.thrusts_n[rotor], 0.0);
                    }
                }
                assert!(constrained > 200, "the active set was exercised ({constrained} of 2000)");
            }
        }
    }

    /// Beyond reach, the constrained solution is never worse than clipping the minimum-norm one.
    #[test]
    fn an_unattainable_wrench_is_approached_at_least_as_well_as_by_clipping() {
        let (g, umax) = paper();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let mut better = 0;
        for rotor in 0..6 {
            let alloc = FaultTolerantAllocator::with_effectiveness(&g, umax, without(rotor, 0.0)).unwrap();
            for _ in 0..500 {
                let w = Vector4::new(
                    rng.random_range(0.0..120.0),
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-2.0..2.0),
                );
                let a = alloc.allocate(&w);
                let clipped = Vec6::from_fn(|i, _| (alloc.pinv * w)[i].clamp(0.0, umax[i]) * (i != rotor) as u8 as f64);
                let clip_res = (alloc.effective_matrix() * clipped - w).norm();
                assert!(a.residual.norm() <= clip_res * (1.0 + 1e-12) + 1e-12, "{} > {clip_res}", a.residual.norm());
                better += (a.residual.norm() < 0.9 * clip_res) as usize;
            }
        }
        assert!(better > 100, "the active set improves on clipping in many cases ({better})");
    }

    /// Hand derivation for rotor 1 lost (`f1 = 0`; rows of eq. 6 with arm 1 m, `h = sqrt(3)/2`,
    /// `k = k_tau / k_f`): thrust `f2 + f3 + f4 + f5 + f6 = T`, roll
    /// `-f2/2 - f3 - f4/2 + f5/2 + f6 = tx`, pitch `h (-f2 + f4 + f5) = ty`, yaw
    /// `k (-f2 + f3 - f4 + f5 - f6) = tz`. With `f5 = a` free, thrust and yaw give
    /// `f3 = (T + tz/k)/2 - a`, pitch `f2 = f4 + a - ty/h`, and the roll row then reduces to
    /// `-3 f4 + sqrt(3) ty - tz/k = tx`: rotor 4, opposite the lost one, must give
    /// `f4 = (sqrt(3) ty - tz/k - tx) / 3`. At hover (no torque) it idles, and every torque
    /// that would need `f4 < 0` is out of reach: `+x`, `-y` and `+z` have zero margin, `-x`,
    /// `+y`, `-z` keep theirs.
    #[test]
    fn losing_rotor_1_idles_rotor_4_and_loses_three_torque_senses() {
        let (g, umax) = paper();
        let (t, k) = (38.149, 3.0811e-7 / 1.2838e-5);
        let healthy = hover_margins(&FaultTolerantAllocator::try_new(&g, umax).unwrap(), t);
        assert!(healthy.hover_attainable && healthy.least_nm() > 0.1, "{healthy:?}");
        let alloc = FaultTolerantAllocator::with_effectiveness(&g, umax, without(0, 0.0)).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let mut met = 0;
        for _ in 0..200 {
            let (tx, ty, tz) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(-0.05..0.05));
            let f4 = (3f64.sqrt() * ty - tz / k - tx) / 3.0;
            let a = alloc.allocate(&Vector4::new(t, tx, ty, tz));
            if f4 < -1e-6 {
                assert!(a.residual.norm() > 1e-9 * t, "f4 = {f4} < 0 needed, yet met: {a:?}");
            } else if a.residual.norm() < 1e-9 * t {
                assert!((a.thrusts_n[3] - f4).abs() < 1e-9 * t, "f4 {} against {f4}", a.thrusts_n[3]);
                met += 1;
            }
        }
        assert!(met > 50, "{met} of 200 torques attainable");
        let m = hover_margins(&alloc, t);
        assert!(m.hover_attainable);
        let [px, nx, py, ny, pz, nz] = m.torque_nm;
        assert!(px < 1e-5 && ny < 1e-5 && pz < 1e-5, "+x, -y, +z lost: {m:?}");
        assert!(nx > 0.1 && py > 0.1 && nz > 0.01, "-x, +y, -z kept: {m:?}");
    }

    #[test]
    fn losing_three_rotors_in_a_row_is_refused() {
        let (g, umax) = paper();
        let e = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        assert!(FaultTolerantAllocator::with_effectiveness(&g, umax, e).is_err());
        assert_eq!(FaultTolerantAllocator::with_effectiveness(&g, umax, [1.5; 6]), Err(AllocationError::BadRotorRange));
    }
}

#[cfg(test)]
mod pinv_tests {
    use super::*;

    /// The fast path (normal equations) and the SVD agree whichever rotors are held.
    #[test]
    fn pseudo_inverse_matches_the_svd_for_every_free_set() {
        let g = crate::allocation_matrix(1.0, 0.024);
        for mask in 0..64u32 {
            let mut a = g;
            for i in (0..6).filter(|i| mask & (1 << i) != 0) {
                a.column_mut(i).fill(0.0);
            }
            let svd = a.svd(true, true);
            let q = svd.pseudo_inverse(1e-12 * svd.singular_values.max().max(f64::MIN_POSITIVE)).unwrap();
            assert!((pseudo_inverse(&a) - q).norm() <= 1e-9 * q.norm().max(1.0), "held rotors {mask:06b}");
        }
    }
}
