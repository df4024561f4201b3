//! The intuition factor beta, eq. (8), with its gradient (analytic or numeric, eq. 9) and Hessian.
//!
//! `beta = acos(u . eta_g)`, with `u` the axis of `R^d (R^e)^T` and `eta_g` the direction to the
//! target. The analytic gradient follows `docs/ivf-math.md`:
//! `d cos/d p_e = -(I - eta eta^T) u / dist`,
//! `d cos/d alpha = -(Jr^{-1}(phi) - u u^T)^T eta / theta` (alpha: base-frame rotation increment),
//! `grad beta(q) = -(J_v^T d cos/d p_e + J_w^T d cos/d alpha) / sin(beta)`.

use crate::cone::AT_TARGET;
use ivf_kinematics::so3::{self, LogResult};
use ivf_kinematics::{Frame, KinematicsData, Robot7, Q7};
use nalgebra::{Matrix3, SMatrix, Vector3};

use std::f64::consts::PI;

/// Target pose `(p_g, R^d)` in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Target position `p_g` (m).
    pub position: Vector3<f64>,
    /// Target orientation `R^d`.
    pub rotation: Matrix3<f64>,
}

impl Target {
    /// A target from a position and a rotation vector (rad, base frame).
    pub fn from_rotation_vector(position: Vector3<f64>, rotvec: Vector3<f64>) -> Self {
        Self {
            position,
            rotation: so3::exp(&rotvec),
        }
    }
}

/// Angle (rad) within which the orientation counts as reached (`theta -> 0`) or as a half turn
/// (`theta -> pi`, where the axis `u` has no sign): beta is undefined there. (ours)
pub const THETA_TOL: f64 = 1e-6;
/// `sin(beta)` below which `grad beta` (which divides by it) is undefined: within 0.06 deg of
/// 0 or 180 deg. It bounds `|grad beta|` by `1e3 |J| (1/dist + 1/theta)`; a smaller value let
/// the gradient reach 1e9 where the rotation axis passes through the target. (ours)
pub const SIN_BETA_TOL: f64 = 1e-3;

/// `theta` below which [`jr_inv_coefficient`] uses its series (the closed form cancels).
pub const SERIES_THETA: f64 = 1e-2;

/// The coefficient `k(theta) = 1/theta^2 - (1 + cos theta) / (2 theta sin theta)` of the inverse
/// right Jacobian of SO(3), `Jr^-1(phi) = I + [phi]/2 + k [phi]^2`. Both terms grow as
/// `1/theta^2` and cancel to 1/12 as `theta -> 0`, so below [`SERIES_THETA`] it is the series
/// `1/12 + theta^2/720 + theta^4/30240` (as Pinocchio's `Jlog3`); its first omitted term,
/// `theta^6/1209600`, is below 1e-18 there.
pub fn jr_inv_coefficient(theta: f64, sin_theta: f64, cos_theta: f64) -> f64 {
    if theta < SERIES_THETA {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 / 30240.0)
    } else {
        1.0 / (theta * theta) - (1.0 + cos_theta) / (2.0 * theta * sin_theta)
    }
}

/// Why beta or its derivatives are undefined at a pose.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum BetaUndefined {
    /// `theta = 0`: the orientation is at the target, the rotation axis `u` is undefined.
    #[error("beta undefined: orientation at target (theta = {theta:.3e} rad)")]
    AtTargetOrientation {
        /// Remaining rotation angle.
        theta: f64,
    },
    /// `theta = pi`: the rotation axis has no sign.
    #[error("beta undefined: half turn from the target orientation (theta = pi - {0:.3e} rad)", PI - theta)]
    HalfTurn {
        /// Remaining rotation angle.
        theta: f64,
    },
    /// The TCP is at the target position: `eta_g` is undefined.
    #[error("beta undefined: TCP at the target position (distance {dist:.3e} m)")]
    AtTargetPosition {
        /// Distance to the target.
        dist: f64,
    },
    /// `sin(beta) = 0`: the gradient of `acos` is unbounded.
    #[error("beta gradient undefined: beta = {beta_deg:.6} deg (sin beta = 0)")]
    Aligned {
        /// beta (deg).
        beta_deg: f64,
    },
}

/// beta and the quantities its gradient needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BetaValue {
    /// beta (rad), in `[0, pi]`.
    pub beta: f64,
    /// Rotation vector `phi = theta u = log(R^d (R^e)^T)`.
    pub phi: Vector3<f64>,
    /// Rotation angle `theta = |phi|`.
    pub theta: f64,
    /// Unit rotation axis `u`.
    pub u: Vector3<f64>,
    /// `eta_g`.
    pub eta: Vector3<f64>,
    /// `|p_g - p_e|`.
    pub dist: f64,
}

/// beta at a TCP pose, eq. (8).
pub fn beta(tcp: &Frame, target: &Target) -> Result<BetaValue, BetaUndefined> {
    beta_with_log(&orientation_log(tcp, target), tcp, target)
}

/// beta at a [`PoseToTarget`], from its log (no second SO(3) log).
pub fn beta_at(pose: &PoseToTarget<'_>) -> Result<BetaValue, BetaUndefined> {
    beta_with_log(&pose.log, pose.tcp(), pose.target)
}

fn beta_with_log(
    log: &LogResult,
    tcp: &Frame,
    target: &Target,
) -> Result<BetaValue, BetaUndefined> {
    beta_parts(log, tcp, target).map(|(b, _, _)| b)
}

/// The TCP at joint positions `q` (its FK and Jacobian in `kin`) toward a target, with the SO(3)
/// log of `R^d (R^e)^T` at that TCP: what beta (eq. 8) with its gradient and Hessian, and the
/// guidance's preferred rotation `g` (eq. 4), read. The one constructor computes the log from
/// `kin`'s TCP, so the log is the pose's by construction and is computed once per step.
#[derive(Clone, Copy, Debug)]
pub struct PoseToTarget<'a> {
    q: &'a Q7,
    kin: &'a KinematicsData<7>,
    target: &'a Target,
    log: LogResult,
}

impl<'a> PoseToTarget<'a> {
    /// The pose whose FK and Jacobian at `q` are in `kin`, toward `target`.
    #[inline]
    pub fn new(q: &'a Q7, kin: &'a KinematicsData<7>, target: &'a Target) -> Self {
        Self {
            q,
            kin,
            target,
            log: orientation_log(&kin.tcp, target),
        }
    }
    /// Joint positions.
    pub fn q(&self) -> &'a Q7 {
        self.q
    }
    /// FK and Jacobian at `q`.
    pub fn kin(&self) -> &'a KinematicsData<7> {
        self.kin
    }
    /// The TCP pose.
    pub fn tcp(&self) -> &'a Frame {
        &self.kin.tcp
    }
    /// The target.
    pub fn target(&self) -> &'a Target {
        self.target
    }
    /// The SO(3) log of `R^d (R^e)^T` at the TCP (`phi` is the guidance's `g`).
    pub fn log(&self) -> &LogResult {
        &self.log
    }
}

/// The SO(3) log of `R^d (R^e)^T` at `tcp`, with its angle, sine and cosine.
pub fn orientation_log(tcp: &Frame, target: &Target) -> LogResult {
    crate::admittance::orientation_log(&tcp.rotation, &target.rotation)
}

/// beta with `sin(theta)` and `cos(theta)`, which the analytic gradient reuses.
fn beta_parts(
    log: &LogResult,
    tcp: &Frame,
    target: &Target,
) -> Result<(BetaValue, f64, f64), BetaUndefined> {
    let (phi, theta) = (log.phi, log.theta);
    if theta < THETA_TOL {
        return Err(BetaUndefined::AtTargetOrientation { theta });
    }
    if theta > PI - THETA_TOL {
        return Err(BetaUndefined::HalfTurn { theta });
    }
    let d = target.position - tcp.translation;
    let dist = d.norm();
    if dist < AT_TARGET {
        return Err(BetaUndefined::AtTargetPosition { dist });
    }
    // (One reciprocal each: a vector divided by a scalar is three divisions.)
    let (u, eta) = (phi * (1.0 / theta), d * (1.0 / dist));
    let beta = u.dot(&eta).clamp(-1.0, 1.0).acos();
    Ok((
        BetaValue {
            beta,
            phi,
            theta,
            u,
            eta,
            dist,
        },
        log.sin_theta,
        log.cos_theta,
    ))
}

crate::option_enum! {
    /// How `grad beta(q)` is computed.
    #[derive(Default)]
    pub enum GradientMethod {
        /// Closed form through the Jacobian (this module's doc).
        #[default]
        Analytic,
        /// Central differences of `beta(q)`, 14 FK evaluations (the paper's eq. 9).
        Numeric,
    }
}

/// beta with its joint-space gradient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BetaGradient {
    /// beta (rad).
    pub beta: f64,
    /// `d beta / d q`.
    pub grad: Q7,
}

/// Step (rad) of the numeric gradient: `(3 eps)^(1/3) ~ 7e-6` balances the `h^2` truncation
/// error of central differences against the `eps/h` rounding error for a function of order 1.
pub const NUMERIC_GRADIENT_STEP: f64 = 6e-6;
/// Step (rad) for the Hessian, by central differences of the analytic gradient (same balance).
pub const HESSIAN_STEP: f64 = 1e-5;

/// Analytic gradient from the TCP pose and Jacobian (rows `[v; omega]`, base frame) at `q`.
pub fn gradient_analytic(
    tcp: &Frame,
    jacobian: &SMatrix<f64, 6, 7>,
    target: &Target,
) -> Result<BetaGradient, BetaUndefined> {
    gradient_analytic_with_log(&orientation_log(tcp, target), tcp, jacobian, target)
}

/// [`gradient_analytic`] from the pose's [`orientation_log`], computed already.
fn gradient_analytic_with_log(
    log: &LogResult,
    tcp: &Frame,
    jacobian: &SMatrix<f64, 6, 7>,
    target: &Target,
) -> Result<BetaGradient, BetaUndefined> {
    gradient_from_parts(beta_parts(log, tcp, target)?, jacobian)
}

/// [`gradient_analytic`] from [`beta_parts`].
#[inline(always)]
fn gradient_from_parts(
    (b, st, ct): (BetaValue, f64, f64),
    jacobian: &SMatrix<f64, 6, 7>,
) -> Result<BetaGradient, BetaUndefined> {
    let cos_b = b.u.dot(&b.eta).clamp(-1.0, 1.0);
    let sin_b = (1.0 - cos_b * cos_b).sqrt();
    if sin_b < SIN_BETA_TOL {
        return Err(BetaUndefined::Aligned {
            beta_deg: b.beta.to_degrees(),
        });
    }
    let dcos_dp = -(b.u - b.eta * cos_b) * (1.0 / b.dist);
    // Jr^{-1}(phi)^T eta = eta - (phi x eta)/2 + k phi x (phi x eta), since [phi]^T = -[phi].
    // Minus u (u^T eta), over theta, negated.
    let k = jr_inv_coefficient(b.theta, st, ct);
    let pxe = b.phi.cross(&b.eta);
    let jt_eta = b.eta - pxe * 0.5 + b.phi.cross(&pxe) * k;
    let dcos_da = -(jt_eta - b.u * cos_b) * (1.0 / b.theta);
    let dcos = nalgebra::Vector6::new(
        dcos_dp.x, dcos_dp.y, dcos_dp.z, dcos_da.x, dcos_da.y, dcos_da.z,
    );
    let grad = -(jacobian.transpose() * dcos) * (1.0 / sin_b);
    Ok(BetaGradient { beta: b.beta, grad })
}

/// Numeric gradient: central differences of `beta(q)` with [`NUMERIC_GRADIENT_STEP`].
/// `scratch` is FK workspace that this overwrites.
pub fn gradient_numeric(
    robot: &Robot7,
    q: &Q7,
    target: &Target,
    scratch: &mut KinematicsData<7>,
) -> Result<BetaGradient, BetaUndefined> {
    robot.forward_kinematics(q, scratch);
    let b0 = beta(&scratch.tcp, target)?;
    if b0.beta.sin() < SIN_BETA_TOL {
        return Err(BetaUndefined::Aligned {
            beta_deg: b0.beta.to_degrees(),
        });
    }
    let h = NUMERIC_GRADIENT_STEP;
    let mut grad = Q7::zeros();
    for i in 0..7 {
        let mut qp = *q;
        qp[i] += h;
        robot.forward_kinematics(&qp, scratch);
        let bp = beta(&scratch.tcp, target)?.beta;
        qp[i] = q[i] - h;
        robot.forward_kinematics(&qp, scratch);
        let bm = beta(&scratch.tcp, target)?.beta;
        grad[i] = (bp - bm) / (2.0 * h);
    }
    Ok(BetaGradient {
        beta: b0.beta,
        grad,
    })
}

/// The gradient by the chosen method at `pose` (the analytic method reads its Jacobian and log);
/// `scratch` is overwritten by the numeric one.
pub fn gradient(
    method: GradientMethod,
    robot: &Robot7,
    pose: &PoseToTarget<'_>,
    scratch: &mut KinematicsData<7>,
) -> Result<BetaGradient, BetaUndefined> {
    match method {
        GradientMethod::Analytic => {
            gradient_analytic_with_log(&pose.log, pose.tcp(), &pose.kin.jacobian, pose.target)
        }
        GradientMethod::Numeric => gradient_numeric(robot, pose.q, pose.target, scratch),
    }
}

crate::option_enum! {
    /// How `H_beta` of eq. (14) is computed.
    #[derive(Default)]
    pub enum HessianMethod {
        /// Closed form through the Jacobian and its derivatives (`docs/beta-hessian.md`).
        #[default]
        Analytic,
        /// Central differences of the analytic gradient, 14 FK + Jacobian evaluations.
        Numeric,
    }
}

/// The Hessian by the chosen method at `pose` (the analytic method reads its Jacobian);
/// `scratch` is overwritten by the numeric one.
pub fn hessian(
    method: HessianMethod,
    robot: &Robot7,
    pose: &PoseToTarget<'_>,
    scratch: &mut KinematicsData<7>,
) -> Result<SMatrix<f64, 7, 7>, BetaUndefined> {
    match method {
        HessianMethod::Analytic => hessian_from_parts::<false>(
            beta_parts(&pose.log, pose.tcp(), pose.target)?,
            &pose.kin.jacobian,
        ),
        HessianMethod::Numeric => hessian_numeric(robot, pose.q, pose.target, scratch),
    }
}

/// [`gradient`] and [`hessian`] by their methods at `pose`, from its one SO(3) log (the results
/// are the two calls').
pub fn gradient_and_hessian(
    gradient_method: GradientMethod,
    hessian_method: HessianMethod,
    robot: &Robot7,
    pose: &PoseToTarget<'_>,
    scratch: &mut KinematicsData<7>,
) -> Result<(BetaGradient, SMatrix<f64, 7, 7>), BetaUndefined> {
    if (gradient_method, hessian_method) == (GradientMethod::Analytic, HessianMethod::Analytic) {
        return gradient_and_hessian_analytic_with_log(
            &pose.log,
            pose.tcp(),
            &pose.kin.jacobian,
            pose.target,
        );
    }
    let g = gradient(gradient_method, robot, pose, scratch)?;
    Ok((g, hessian(hessian_method, robot, pose, scratch)?))
}

/// Hessian `H_beta` of eq. (14): central differences of the analytic gradient, symmetrised.
pub fn hessian_numeric(
    robot: &Robot7,
    q: &Q7,
    target: &Target,
    scratch: &mut KinematicsData<7>,
) -> Result<SMatrix<f64, 7, 7>, BetaUndefined> {
    let h = gradient_differences(robot, q, target, scratch)?;
    Ok((h + h.transpose()) * 0.5)
}

/// `theta` below which [`jr_inv_coefficient_derivative`] uses its series.
pub const SERIES_THETA_DERIVATIVE: f64 = 0.2;

/// `dk/dtheta` of [`jr_inv_coefficient`]: `-2/theta^3 + 1/(2 theta (1 - cos)) + (1 + cos) /
/// (2 theta^2 sin)`. The terms grow as `1/theta^3` and cancel to `theta/360` (relative rounding
/// error about `720 eps / theta^4`), so below [`SERIES_THETA_DERIVATIVE`] it is the series
/// `theta/360 + theta^3/7560 + theta^5/201600 + theta^7/5987520` (the derivative of `k`'s series;
/// the first omitted term is about `5e-9 theta^9`, below 1e-11 relative there; at the switch the
/// two differ by about 1e-10 relative, the closed form's rounding).
pub fn jr_inv_coefficient_derivative(theta: f64, sin_theta: f64, cos_theta: f64) -> f64 {
    if theta < SERIES_THETA_DERIVATIVE {
        let t2 = theta * theta;
        theta * (1.0 / 360.0 + t2 * (1.0 / 7560.0 + t2 * (1.0 / 201600.0 + t2 / 5987520.0)))
    } else {
        // 1 - cos without cancellation: sin^2 / (1 + cos) while cos > 0.
        let one_minus_cos = if cos_theta > 0.0 {
            sin_theta * sin_theta / (1.0 + cos_theta)
        } else {
            1.0 - cos_theta
        };
        -2.0 / (theta * theta * theta)
            + 1.0 / (2.0 * theta * one_minus_cos)
            + (1.0 + cos_theta) / (2.0 * theta * theta * sin_theta)
    }
}

/// Analytic Hessian `H_beta` from the TCP pose and Jacobian at `q` (derivation:
/// `docs/beta-hessian.md`): with `c = cos beta = u . eta`, `w = d c / d x` (the analytic
/// gradient's pose part) and `M = d w / d x` (x: TCP position and base-frame rotation increment),
/// `H_c = J^T M J + T`, where `T` holds `w . d J_i / d q_j` from the Jacobian's own columns
/// (`d J_i / d q_j = z_min(i,j) x J_max(i,j)` on the linear rows, `z_j x z_i` for `j <= i` on the
/// angular rows), and `H_beta = -H_c / sin beta - cos beta / sin^3 beta grad_c grad_c^T`.
/// Symmetric by construction: the lower triangle, mirrored (computing both triangles, each by
/// its own formula for `T`, agrees to rounding; a test checks it).
pub fn hessian_analytic(
    tcp: &Frame,
    jacobian: &SMatrix<f64, 6, 7>,
    target: &Target,
) -> Result<SMatrix<f64, 7, 7>, BetaUndefined> {
    hessian_from_parts::<false>(
        beta_parts(&orientation_log(tcp, target), tcp, target)?,
        jacobian,
    )
}

/// [`gradient_analytic`] and [`hessian_analytic`] together, from one SO(3) log (the results are
/// the same as the two calls').
pub fn gradient_and_hessian_analytic(
    tcp: &Frame,
    jacobian: &SMatrix<f64, 6, 7>,
    target: &Target,
) -> Result<(BetaGradient, SMatrix<f64, 7, 7>), BetaUndefined> {
    gradient_and_hessian_analytic_with_log(&orientation_log(tcp, target), tcp, jacobian, target)
}

/// [`gradient_and_hessian_analytic`] from the pose's [`orientation_log`], computed already.
fn gradient_and_hessian_analytic_with_log(
    log: &LogResult,
    tcp: &Frame,
    jacobian: &SMatrix<f64, 6, 7>,
    target: &Target,
) -> Result<(BetaGradient, SMatrix<f64, 7, 7>), BetaUndefined> {
    let parts = beta_parts(log, tcp, target)?;
    let g = gradient_from_parts(parts, jacobian)?;
    Ok((g, hessian_from_parts::<false>(parts, jacobian)?))
}

/// [`hessian_analytic`] with each triangle from its own formula for `w . dJ_i/dq_j` (a test of
/// the derivation: the two agree to rounding only if it is right).
#[cfg(test)]
fn hessian_analytic_raw(
    tcp: &Frame,
    jacobian: &SMatrix<f64, 6, 7>,
    target: &Target,
) -> Result<SMatrix<f64, 7, 7>, BetaUndefined> {
    hessian_from_parts::<true>(
        beta_parts(&orientation_log(tcp, target), tcp, target)?,
        jacobian,
    )
}

/// [`hessian_analytic`] from [`beta_parts`]: the lower triangle, mirrored (symmetric by
/// construction), or with `RAW` both triangles, each from its own formula.
#[inline]
fn hessian_from_parts<const RAW: bool>(
    (b, st, ct): (BetaValue, f64, f64),
    jacobian: &SMatrix<f64, 6, 7>,
) -> Result<SMatrix<f64, 7, 7>, BetaUndefined> {
    let c = b.u.dot(&b.eta).clamp(-1.0, 1.0);
    let s = (1.0 - c * c).sqrt();
    if s < SIN_BETA_TOL {
        return Err(BetaUndefined::Aligned {
            beta_deg: b.beta.to_degrees(),
        });
    }
    let (u, eta, phi, theta, d) = (b.u, b.eta, b.phi, b.theta, b.dist);
    // Reciprocals once: a matrix divided by a scalar is a division per entry (49 for the
    // result), which cost more than the rest of the arithmetic here.
    let (inv_theta, inv_d, inv_s) = (1.0 / theta, 1.0 / d, 1.0 / s);
    let id = Matrix3::identity();
    let p = id - eta * eta.transpose();
    let pu = u - eta * c;
    // Jr^-1(phi) = I + [phi]/2 + k [phi]^2; du/dalpha = -Qm with Qm = (I - u u^T) Jr^-1 / theta.
    let k = jr_inv_coefficient(theta, st, ct);
    let phix = phi.cross_matrix();
    let jr_inv = id + phix * 0.5 + phix * phix * k;
    let iuu = id - u * u.transpose();
    let qm = iuu * jr_inv * inv_theta;
    // w = [w_p; w_a] = d cos(beta) / d x.
    let w_p = -pu * inv_d;
    let w_a = -qm.transpose() * eta;
    // M = d w / d x in blocks.
    let m_pp = -(p * c + eta * pu.transpose() + pu * eta.transpose()) * (inv_d * inv_d);
    let m_pa = p * qm * inv_d;
    let m_ap = qm.transpose() * p * inv_d;
    // w_a = -f(phi), f = (Jr^-T eta - c u) / theta, and d phi / d alpha = -Jr^-1, so
    // d w_a / d alpha = (df/dphi) Jr^-1.
    let pxe = phi.cross(&eta);
    let g = eta - pxe * 0.5 + phi.cross(&pxe) * k;
    let dk = jr_inv_coefficient_derivative(theta, st, ct);
    let dg = eta.cross_matrix() * 0.5
        + (id * phi.dot(&eta) + phi * eta.transpose() - eta * phi.transpose() * 2.0) * k
        + phi.cross(&pxe) * u.transpose() * dk;
    let dh = (u * eta.transpose() * iuu + iuu * c) * inv_theta;
    let df = (dg - dh) * inv_theta - (g - u * c) * u.transpose() * (inv_theta * inv_theta);
    let m_aa = df * jr_inv;
    // J^T M J, by blocks of the linear (v) and angular (o) rows.
    let jv = jacobian.fixed_rows::<3>(0);
    let jo = jacobian.fixed_rows::<3>(3);
    let mj_v = m_pp * jv + m_pa * jo;
    let mj_o = m_ap * jv + m_aa * jo;
    // T: w . dJ_i/dq_j, as dot products with w_p x z_j and w_a x z_j (a . (b x c) = c . (a x b)):
    // j <= i: w_p . (z_j x v_i) + w_a . (z_j x z_i); j > i: w_p . (z_i x v_j).
    let wpz: [Vector3<f64>; 7] = std::array::from_fn(|j| w_p.cross(&jo.column(j)));
    let waz: [Vector3<f64>; 7] = std::array::from_fn(|j| w_a.cross(&jo.column(j)));
    let grad_c = jv.transpose() * w_p + jo.transpose() * w_a;
    let outer = c * inv_s * inv_s * inv_s;
    if !RAW {
        // For j <= i, (J'MJ + T)_ij = [v_i; z_i] . ([MJ_j]_v + w_p x z_j; [MJ_j]_o + w_a x z_j):
        // 28 dot products of six instead of two 7x3 by 3x7 products, the T loop and a
        // symmetrisation.
        let mut h = SMatrix::<f64, 7, 7>::zeros();
        for j in 0..7 {
            let cv = mj_v.column(j) + wpz[j];
            let co = mj_o.column(j) + waz[j];
            for i in j..7 {
                let x = jv.column(i).dot(&cv) + jo.column(i).dot(&co);
                let v = -x * inv_s - grad_c[i] * grad_c[j] * outer;
                h[(i, j)] = v;
                h[(j, i)] = v;
            }
        }
        return Ok(h);
    }
    let mut hc = jv.transpose() * mj_v + jo.transpose() * mj_o;
    for i in 0..7 {
        let (zi, vi) = (jo.column(i), jv.column(i));
        for j in 0..7 {
            hc[(i, j)] += if j <= i {
                vi.dot(&wpz[j]) + zi.dot(&waz[j])
            } else {
                jv.column(j).dot(&wpz[i])
            };
        }
    }
    Ok(-hc * inv_s - grad_c * grad_c.transpose() * outer)
}

/// Column `i`: central difference of the analytic gradient along `q_i` (not symmetrised).
fn gradient_differences(
    robot: &Robot7,
    q: &Q7,
    target: &Target,
    scratch: &mut KinematicsData<7>,
) -> Result<SMatrix<f64, 7, 7>, BetaUndefined> {
    // The centre must be defined too: its neighbours can be defined where it is not.
    robot.fk_jacobian(q, scratch);
    gradient_analytic(&scratch.tcp, &scratch.jacobian, target)?;
    let h = HESSIAN_STEP;
    let mut hess = SMatrix::<f64, 7, 7>::zeros();
    for i in 0..7 {
        let mut qp = *q;
        qp[i] += h;
        robot.fk_jacobian(&qp, scratch);
        let gp = gradient_analytic(&scratch.tcp, &scratch.jacobian, target)?.grad;
        qp[i] = q[i] - h;
        robot.fk_jacobian(&qp, scratch);
        let gm = gradient_analytic(&scratch.tcp, &scratch.jacobian, target)?.grad;
        hess.set_column(i, &((gp - gm) / (2.0 * h)));
    }
    Ok(hess)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_kinematics::kuka_lbr_med7_r800;
    use proptest::prelude::*;

    /// A random state away from the undefined sets: q within limits, a target 5-50 cm away and
    /// 0.2 to pi-0.2 rad off in orientation, with sin(beta) > 0.1.
    fn state() -> impl Strategy<Value = (Q7, Target)> {
        (
            proptest::collection::vec(-1.0..1.0f64, 7),
            (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
            0.05..0.5f64,
            (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
            0.2..(PI - 0.2),
        )
            .prop_filter_map(
                "beta near 0 or pi, or degenerate direction",
                |(qv, d, dist, r, theta)| {
                    let kuka = kuka_lbr_med7_r800();
                    let q = Q7::from_fn(|i, _| qv[i] * kuka.upper()[i] * 0.95);
                    let (d, r) = (Vector3::new(d.0, d.1, d.2), Vector3::new(r.0, r.1, r.2));
                    if d.norm() < 0.1 || r.norm() < 0.1 {
                        return None;
                    }
                    let mut kin = KinematicsData::new(&kuka);
                    kuka.forward_kinematics(&q, &mut kin);
                    let target = Target {
                        position: kin.tcp.translation + d.normalize() * dist,
                        rotation: so3::exp(&(r.normalize() * theta)) * kin.tcp.rotation,
                    };
                    let b = beta(&kin.tcp, &target).ok()?;
                    (b.beta.sin() > 0.1).then_some((q, target))
                },
            )
    }

    /// `cases` drawn from a fixed seed, for the Hessian tests: on rare strongly curved states the
    /// finite-difference references themselves err beyond the tolerances (analytic vs numeric
    /// 1e-6, numeric vs second differences 1e-4), which a random seed turns into a flaky run.
    fn fixed_seed(cases: u32) -> ProptestConfig {
        ProptestConfig {
            cases,
            rng_seed: proptest::test_runner::RngSeed::Fixed(20261213),
            ..ProptestConfig::default()
        }
    }

    fn rel_diff(a: &Q7, b: &Q7) -> f64 {
        (a - b).amax() / a.amax().max(1.0)
    }

    #[test]
    fn beta_is_the_angle_between_axis_and_direction() {
        let tcp = Frame::identity();
        let target =
            Target::from_rotation_vector(Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.0, 0.5));
        assert!((beta(&tcp, &target).unwrap().beta.to_degrees() - 90.0).abs() < 1e-12);
        let target =
            Target::from_rotation_vector(Vector3::new(0.3, 0.0, 0.3), Vector3::new(0.0, 0.0, 0.5));
        assert!((beta(&tcp, &target).unwrap().beta.to_degrees() - 45.0).abs() < 1e-12);
    }

    #[test]
    fn undefined_sets_are_reported_not_nan() {
        let kuka = kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&[0.1, 0.5, 0.0, -1.0, 0.2, 0.6, 0.0]);
        let mut kin = KinematicsData::new(&kuka);
        let mut scratch = kin.clone();
        kuka.fk_jacobian(&q, &mut kin);
        let p = kin.tcp.translation;
        let r = kin.tcp.rotation;
        let u = Vector3::new(0.0, 0.0, 1.0);
        let cases = [
            (
                Target {
                    position: p + Vector3::x() * 0.1,
                    rotation: r,
                },
                "orientation",
            ),
            (
                Target {
                    position: p,
                    rotation: so3::exp(&(u * 0.5)) * r,
                },
                "position",
            ),
            (
                Target {
                    position: p + u * 0.1,
                    rotation: so3::exp(&(u * 0.5)) * r,
                },
                "aligned",
            ),
            (
                Target {
                    position: p + Vector3::x() * 0.1,
                    rotation: so3::exp(&(u * PI)) * r,
                },
                "half turn",
            ),
        ];
        // Each case must fail for its own reason, not for any reason.
        let reason = |e: BetaUndefined| match e {
            BetaUndefined::AtTargetOrientation { .. } => "orientation",
            BetaUndefined::AtTargetPosition { .. } => "position",
            BetaUndefined::Aligned { .. } => "aligned",
            BetaUndefined::HalfTurn { .. } => "half turn",
        };
        for (t, what) in cases {
            assert_eq!(
                beta(&kin.tcp, &t).err().map(reason).unwrap_or("aligned"),
                what
            );
            for m in [GradientMethod::Analytic, GradientMethod::Numeric] {
                let res = gradient(m, &kuka, &PoseToTarget::new(&q, &kin, &t), &mut scratch);
                assert_eq!(res.map_err(reason).err(), Some(what), "{what} with {m:?}");
            }
            for m in [HessianMethod::Analytic, HessianMethod::Numeric] {
                let res = hessian(m, &kuka, &PoseToTarget::new(&q, &kin, &t), &mut scratch);
                assert_eq!(
                    res.map_err(reason).err(),
                    Some(what),
                    "{what}: Hessian {m:?}"
                );
            }
        }
    }

    #[test]
    fn gradient_method_names_agree_on_the_command_line_and_in_files() {
        crate::options::assert_serde_names::<GradientMethod>();
    }

    #[test]
    fn jr_inv_coefficient_is_accurate_at_small_and_large_angles() {
        // Reference: the series to theta^6 for small angles (error < theta^8 / 47900160), and
        // 1/theta^2 - cot(theta/2) / (2 theta) (the same function, another formula) for large.
        for theta in [1e-8, 1e-6, 1e-4, 1e-3, 5e-3, 9.9e-3] {
            let t2: f64 = theta * theta;
            let reference = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0;
            let k = jr_inv_coefficient(theta, theta.sin(), theta.cos());
            assert!(
                (k - reference).abs() < 1e-15,
                "theta {theta}: {k} vs {reference}"
            );
        }
        for theta in [0.0100001, 0.1, 1.0, 2.0, 3.0] {
            let reference = 1.0 / (theta * theta) - 1.0 / ((theta / 2.0_f64).tan() * 2.0 * theta);
            let k = jr_inv_coefficient(theta, theta.sin(), theta.cos());
            assert!(
                (k - reference).abs() < 1e-11,
                "theta {theta}: {k} vs {reference}"
            );
        }
    }

    #[test]
    fn the_gradient_is_bounded_near_alignment() {
        // The rotation axis tilted by `tilt` from the direction to the target: beta = tilt.
        let tcp = Frame::identity();
        let jacobian = SMatrix::<f64, 6, 7>::from_fn(|i, j| if i == j % 6 { 1.0 } else { 0.1 });
        for tilt in [1e-6f64, 1e-4, 5e-4] {
            let axis = Vector3::new(tilt.cos(), tilt.sin(), 0.0);
            let target = Target::from_rotation_vector(Vector3::new(0.2, 0.0, 0.0), axis * 0.5);
            let res = gradient_analytic(&tcp, &jacobian, &target);
            assert!(
                matches!(res, Err(BetaUndefined::Aligned { .. })),
                "tilt {tilt}: {res:?}"
            );
        }
        // Just outside the tolerance the gradient exists and obeys the stated bound.
        let tilt = 2e-3f64;
        let axis = Vector3::new(tilt.cos(), tilt.sin(), 0.0);
        let target = Target::from_rotation_vector(Vector3::new(0.2, 0.0, 0.0), axis * 0.5);
        let g = gradient_analytic(&tcp, &jacobian, &target).unwrap();
        let bound = jacobian.norm() * (1.0 / 0.2 + 1.0 / 0.5) * 4.0 / SIN_BETA_TOL;
        assert!(g.grad.norm() < bound, "{} >= {bound}", g.grad.norm());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        #[test]
        fn analytic_gradient_matches_numeric((q, target) in state()) {
            let kuka = kuka_lbr_med7_r800();
            let mut kin = KinematicsData::new(&kuka);
            let mut scratch = kin.clone();
            kuka.fk_jacobian(&q, &mut kin);
            let a = gradient(GradientMethod::Analytic, &kuka, &PoseToTarget::new(&q, &kin, &target), &mut scratch).unwrap();
            let n = gradient(GradientMethod::Numeric, &kuka, &PoseToTarget::new(&q, &kin, &target), &mut scratch).unwrap();
            // beta itself against an independent construction: nalgebra's axis-angle of the
            // rotation still to go, and the direction to the target.
            kuka.forward_kinematics(&q, &mut scratch);
            let rel = nalgebra::Rotation3::from_matrix_unchecked(target.rotation * scratch.tcp.rotation.transpose());
            let (axis, _) = rel.axis_angle().unwrap();
            let eta = (target.position - scratch.tcp.translation).normalize();
            let reference = axis.dot(&eta).clamp(-1.0, 1.0).acos();
            prop_assert!((a.beta - reference).abs() < 1e-9, "{} vs {}", a.beta, reference);
            prop_assert!(rel_diff(&a.grad, &n.grad) < 1e-6, "analytic {:?} numeric {:?}", a.grad, n.grad);
        }
    }

    proptest! {
        // Fixed seed (see `fixed_seed`): the second differences of beta are the inaccurate side.
        #![proptest_config(fixed_seed(300))]

        #[test]
        fn hessian_is_symmetric_and_matches_differences_of_the_gradient((q, target) in state()) {
            let kuka = kuka_lbr_med7_r800();
            let mut scratch = KinematicsData::new(&kuka);
            // The raw differences of a true gradient field are symmetric up to the differencing
            // error: a wrong analytic gradient would not be.
            let raw = gradient_differences(&kuka, &q, &target, &mut scratch).unwrap();
            prop_assert!((raw - raw.transpose()).amax() < 1e-5 * raw.amax().max(1.0), "{}", raw - raw.transpose());
            let h = hessian_numeric(&kuka, &q, &target, &mut scratch).unwrap();
            // Independent check: second differences of beta itself, a different step and formula.
            let b = |q: &Q7, s: &mut KinematicsData<7>| {
                kuka.forward_kinematics(q, s);
                beta(&s.tcp, &target).unwrap().beta
            };
            let e = 1e-4;
            let scale = h.amax().max(1.0);
            for i in 0..7 {
                for j in 0..7 {
                    let mut qs = [q; 4];
                    qs[0][i] += e; qs[0][j] += e;
                    qs[1][i] += e; qs[1][j] -= e;
                    qs[2][i] -= e; qs[2][j] += e;
                    qs[3][i] -= e; qs[3][j] -= e;
                    let f: Vec<f64> = qs.iter().map(|x| b(x, &mut scratch)).collect();
                    let fd = (f[0] - f[1] - f[2] + f[3]) / (4.0 * e * e);
                    prop_assert!((fd - h[(i, j)]).abs() < 1e-4 * scale, "H[{},{}] = {} vs {}", i, j, h[(i, j)], fd);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(fixed_seed(3000))]

        #[test]
        fn analytic_hessian_matches_central_differences_of_the_gradient((q, target) in state()) {
            let kuka = kuka_lbr_med7_r800();
            let mut kin = KinematicsData::new(&kuka);
            kuka.fk_jacobian(&q, &mut kin);
            let raw = hessian_analytic_raw(&kin.tcp, &kin.jacobian, &target).unwrap();
            let scale = raw.amax().max(1.0);
            // Symmetric before symmetrisation: each half comes from a different formula.
            prop_assert!((raw - raw.transpose()).amax() < 1e-10 * scale, "{}", raw - raw.transpose());
            let mut scratch = KinematicsData::new(&kuka);
            let n = hessian(HessianMethod::Numeric, &kuka, &PoseToTarget::new(&q, &kin, &target), &mut scratch).unwrap();
            let a = hessian(HessianMethod::Analytic, &kuka, &PoseToTarget::new(&q, &kin, &target), &mut scratch).unwrap();
            let rel = (a - n).amax() / n.amax().max(1.0);
            prop_assert!(rel < 1e-6, "relative difference {rel:e}\nanalytic {a}\nnumeric {n}");
            // The mirrored lower triangle is the raw matrix's symmetric part, to rounding.
            let sym = (raw + raw.transpose()) * 0.5;
            prop_assert!((a - sym).amax() < 1e-12 * scale, "{}", a - sym);
            prop_assert_eq!(a, a.transpose());
            // The combined call is the two calls, to the bit.
            let (g2, h2) = gradient_and_hessian_analytic(&kin.tcp, &kin.jacobian, &target).unwrap();
            prop_assert_eq!(g2, gradient_analytic(&kin.tcp, &kin.jacobian, &target).unwrap());
            prop_assert_eq!(h2, a);
            let pose = PoseToTarget::new(&q, &kin, &target);
            let (g3, h3) = gradient_and_hessian(GradientMethod::Analytic, HessianMethod::Analytic, &kuka, &pose, &mut scratch).unwrap();
            prop_assert_eq!((g3, h3), (g2, h2));
            prop_assert_eq!(beta_at(&pose).unwrap(), beta(&kin.tcp, &target).unwrap());
        }
    }

    #[test]
    fn analytic_hessian_holds_for_small_remaining_rotations_and_joint_placement_arms() {
        // Below SERIES_THETA_DERIVATIVE (0.2) the series of dk/dtheta takes over; the Panda from its
        // URDF has a Jacobian of the same structure (rows [v; omega], base frame).
        let panda = Robot7::from_urdf_file(
            std::path::Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../robots/franka_panda.urdf"
            )),
            &ivf_kinematics::UrdfChain {
                base: None,
                tip: Some("panda_hand_tcp".into()),
            },
        )
        .unwrap();
        let kuka = kuka_lbr_med7_r800();
        for robot in [&kuka, &panda] {
            let q = Q7::from_column_slice(&[0.3, -0.4, 0.2, -1.6, 0.1, 1.2, 0.4]);
            let mut kin = KinematicsData::new(robot);
            robot.fk_jacobian(&q, &mut kin);
            for theta in [0.02, 0.1999, 0.2001, 0.5, 2.9] {
                let target = Target {
                    position: kin.tcp.translation + Vector3::new(0.1, 0.2, -0.05),
                    rotation: so3::exp(&(Vector3::new(0.3, -0.5, 0.8).normalize() * theta))
                        * kin.tcp.rotation,
                };
                let mut scratch = KinematicsData::new(robot);
                let n = hessian(
                    HessianMethod::Numeric,
                    robot,
                    &PoseToTarget::new(&q, &kin, &target),
                    &mut scratch,
                )
                .unwrap();
                let a = hessian(
                    HessianMethod::Analytic,
                    robot,
                    &PoseToTarget::new(&q, &kin, &target),
                    &mut scratch,
                )
                .unwrap();
                let rel = (a - n).amax() / n.amax().max(1.0);
                assert!(rel < 1e-6, "theta {theta}: relative difference {rel:e}");
            }
        }
    }

    #[test]
    fn the_derivative_of_the_jr_inverse_coefficient_is_continuous_and_correct() {
        let k = |t: f64| jr_inv_coefficient(t, t.sin(), t.cos());
        let dk = |t: f64| jr_inv_coefficient_derivative(t, t.sin(), t.cos());
        let a = SERIES_THETA_DERIVATIVE;
        let jump = (dk(a * (1.0 - 1e-12)) - dk(a * (1.0 + 1e-12))).abs();
        // The closed form's rounding there: about 720 eps / theta^4 = 1e-10 relative.
        assert!(jump < 1e-9 * dk(a), "jump {jump:e} at {a}");
        for t in [1e-4f64, 0.05, 0.2, 1.0, 2.5, 3.0] {
            // k's closed form cancels to about eps / theta^2 above 1e-2, so the differences need
            // a wide step: truncation and rounding then stay below 1e-5 relative. (A sanity check
            // of the formula; the Hessian test is the precise one.)
            let h = if t < 0.01 { 1e-5 } else { 1e-3 };
            let fd = (k(t + h) - k(t - h)) / (2.0 * h);
            assert!(
                (dk(t) - fd).abs() < 1e-5 * dk(t).abs() + 1e-10,
                "theta {t}: {} vs {fd}",
                dk(t)
            );
        }
    }

    #[test]
    fn near_a_half_turn_the_derivative_keeps_its_accuracy() {
        // Reference: the closed form with 1 - cos theta = 2 sin^2(theta / 2), free of the
        // cancellation that 1 + cos (near pi) or 1 - cos (near 0) would bring.
        for t in [0.25f64, 1.0, 2.0, 3.0, PI - 1e-3, PI - 1e-4] {
            let (st, ct) = (t.sin(), t.cos());
            let one_minus_cos = 2.0 * (t / 2.0).sin().powi(2);
            let reference = -2.0 / (t * t * t)
                + 1.0 / (2.0 * t * one_minus_cos)
                + (1.0 + ct) / (2.0 * t * t * st);
            let dk = jr_inv_coefficient_derivative(t, st, ct);
            assert!(
                (dk - reference).abs() < 1e-12 * reference.abs(),
                "theta {t}: {dk} vs {reference}"
            );
        }
    }

    /// A pose away from the undefined sets, and its target.
    fn a_pose() -> (Robot7, Q7, KinematicsData<7>, Target) {
        let robot = kuka_lbr_med7_r800();
        let q = Q7::from_column_slice(&[0.3, -0.5, 0.2, -1.1, 0.4, 0.9, -0.2]);
        let mut kin = KinematicsData::new(&robot);
        robot.fk_jacobian(&q, &mut kin);
        let target = Target::from_rotation_vector(
            nalgebra::Vector3::new(0.4, 0.1, 0.5),
            nalgebra::Vector3::new(0.2, -0.3, 0.6),
        );
        (robot, q, kin, target)
    }

    #[test]
    fn the_pose_to_target_gives_back_what_it_was_built_from() {
        let (robot, q, kin, target) = a_pose();
        let pose = PoseToTarget::new(&q, &kin, &target);
        assert_eq!(*pose.q(), q);
        assert_eq!(pose.kin().jacobian, kin.jacobian);
        assert_eq!(*pose.tcp(), kin.tcp);
        assert_eq!(*pose.target(), target);
        assert_eq!(pose.log().phi, orientation_log(&kin.tcp, &target).phi);
        // The numeric gradient through the pose is the one at the pose's q.
        let mut scratch = kin.clone();
        let g = gradient(GradientMethod::Numeric, &robot, &pose, &mut scratch).unwrap();
        let direct = gradient_numeric(&robot, &q, &target, &mut scratch).unwrap();
        assert_eq!(g, direct);
    }

    #[test]
    fn gradient_and_hessian_are_the_two_calls_for_every_method_pair() {
        let (robot, q, kin, target) = a_pose();
        let pose = PoseToTarget::new(&q, &kin, &target);
        let mut scratch = kin.clone();
        for gm in [GradientMethod::Analytic, GradientMethod::Numeric] {
            for hm in [HessianMethod::Analytic, HessianMethod::Numeric] {
                let (g, h) = gradient_and_hessian(gm, hm, &robot, &pose, &mut scratch).unwrap();
                let g1 = gradient(gm, &robot, &pose, &mut scratch).unwrap();
                let h1 = hessian(hm, &robot, &pose, &mut scratch).unwrap();
                // The analytic pair shares its intermediate values: equal to rounding.
                assert!(
                    (g.grad - g1.grad).amax() <= 1e-14 * g1.grad.amax(),
                    "{gm} {hm}"
                );
                assert!((h - h1).amax() <= 1e-13 * h1.amax(), "{gm} {hm}");
                if (gm, hm) != (GradientMethod::Analytic, HessianMethod::Analytic) {
                    assert_eq!((g, h), (g1, h1), "{gm} {hm}: the two calls themselves");
                }
            }
        }
    }

    #[test]
    fn beta_is_defined_at_its_tolerances_and_undefined_beyond() {
        // The undefined sets are open at their tolerances: exactly at a tolerance beta exists.
        let log = |theta: f64| ivf_kinematics::so3::LogResult {
            phi: nalgebra::Vector3::new(0.0, 0.0, theta),
            theta,
            sin_theta: theta.sin(),
            cos_theta: theta.cos(),
        };
        let tcp = Frame::identity();
        let at = |x: f64| {
            Target::from_rotation_vector(
                nalgebra::Vector3::new(x, 0.0, 0.0),
                nalgebra::Vector3::zeros(),
            )
        };
        let far = at(0.3);
        assert!(beta_parts(&log(THETA_TOL), &tcp, &far).is_ok());
        assert!(beta_parts(&log(THETA_TOL * 0.5), &tcp, &far).is_err());
        assert!(beta_parts(&log(PI - THETA_TOL), &tcp, &far).is_ok());
        assert!(beta_parts(&log(PI - THETA_TOL * 0.5), &tcp, &far).is_err());
        assert!(beta_parts(&log(0.5), &tcp, &at(AT_TARGET)).is_ok());
        assert!(beta_parts(&log(0.5), &tcp, &at(AT_TARGET * 0.5)).is_err());
    }
}
