//! Inverse kinematics by damped least squares on the geometric Jacobian, with restarts.

use super::panda::{self, Config, DOF};
use super::rng::Rng;
use nalgebra::{Isometry3, Matrix6, SMatrix, Vector6};

/// Position within 0.1 mm, orientation within a milliradian.
const POS_TOL: f64 = 1e-4;
const ROT_TOL: f64 = 1e-3;
const DAMPING: f64 = 0.02;

/// The tool-pose error (position, rotation vector) at `q`.
fn error(base: &Isometry3<f64>, q: &Config, target: &Isometry3<f64>) -> Vector6<f64> {
    let f = panda::fk(base, q);
    let dp = target.translation.vector - f.tcp.translation.vector;
    let dr = (target.rotation * f.tcp.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Descends from `seed`; `Some` when it converges within the limits.
pub fn descend(
    base: &Isometry3<f64>,
    seed: &Config,
    target: &Isometry3<f64>,
    iters: usize,
) -> Option<Config> {
    let mut q = *seed;
    for _ in 0..iters {
        let f = panda::fk(base, &q);
        let dp = target.translation.vector - f.tcp.translation.vector;
        let dr = (target.rotation * f.tcp.rotation.inverse()).scaled_axis();
        if dp.norm() < POS_TOL && dr.norm() < ROT_TOL {
            return panda::within_limits(&q).then_some(q);
        }
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        let p = f.tcp.translation.vector;
        let mut j = SMatrix::<f64, 6, DOF>::zeros();
        for (i, (z, o)) in f.axes().iter().enumerate() {
            let v = z.cross(&(p - o.coords));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(z);
        }
        let jjt = j * j.transpose() + Matrix6::identity() * (DAMPING * DAMPING);
        let step = j.transpose() * jjt.try_inverse()? * e;
        let n = step.amax();
        let scale = if n > 0.3 { 0.3 / n } else { 1.0 };
        for i in 0..DOF {
            q[i] += step[i] * scale;
        }
        panda::clamp(&mut q);
    }
    let e = error(base, &q, target);
    (e.fixed_rows::<3>(0).norm() < POS_TOL
        && e.fixed_rows::<3>(3).norm() < ROT_TOL
        && panda::within_limits(&q))
    .then_some(q)
}

/// Solutions for a tool pose: from `seed` first, then from random restarts; each accepted by
/// `ok` (collision-free, say). Returns the first accepted, or `None` after `restarts`.
pub fn solve(
    base: &Isometry3<f64>,
    seed: &Config,
    target: &Isometry3<f64>,
    restarts: usize,
    rng: &mut Rng,
    ok: &mut dyn FnMut(&Config) -> bool,
) -> Option<Config> {
    let mut start = *seed;
    for k in 0..=restarts {
        if k > 0 {
            for (i, s) in start.iter_mut().enumerate() {
                *s = rng.range(panda::LOWER[i], panda::UPPER[i]);
            }
        }
        if let Some(q) = descend(base, &start, target, 200)
            && ok(&q)
        {
            return Some(q);
        }
    }
    None
}
