//! Random I-VF states, the workload of tests, problem export, latency, stress and benchmarks: a
//! configuration, a fixture and a wrench, drawn by seed over the workspace and in the hard places
//! (cone boundary, target, singular configurations). The one generator of the workspace.

use ivf_guidance::{GuidanceParams, Target};
use ivf_kinematics::{so3, KinematicsData, Robot7, Q7};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

/// Where a state is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateKind {
    /// Anywhere in the workspace, the TCP inside or outside the cone.
    General,
    /// The TCP within a few percent of the cone boundary.
    NearBoundary,
    /// The TCP within millimetres and degrees of the target.
    NearTarget,
    /// Within 0.05 rad of a singular configuration (q2, q4 or q6 near zero).
    NearSingular,
    /// One or two joints within 1e-6 to 2e-4 rad of a position limit, so that the
    /// position-derived velocity bound `(limit - q)/T` (T = 1 ms) is below the speeds a push
    /// asks for (not in [`StateKind::ALL`], so the reference set's cycle is unchanged).
    NearJointLimit,
}

impl StateKind {
    /// Every kind, in the order [`random_states`] cycles through them.
    pub const ALL: [StateKind; 4] = [
        StateKind::General,
        StateKind::NearBoundary,
        StateKind::NearTarget,
        StateKind::NearSingular,
    ];

    /// Name for files and tables.
    pub fn name(&self) -> &'static str {
        match self {
            StateKind::General => "general",
            StateKind::NearBoundary => "near_boundary",
            StateKind::NearTarget => "near_target",
            StateKind::NearSingular => "near_singular",
            StateKind::NearJointLimit => "near_joint_limit",
        }
    }
}

/// One state of the I-VF pipeline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IvfState {
    /// How it was drawn.
    pub kind: StateKind,
    /// Joint positions.
    pub q: Q7,
    /// Fixture start `p_i`.
    pub start: Vector3<f64>,
    /// Target pose.
    pub target: Target,
    /// Operator force (N).
    pub force: Vector3<f64>,
    /// Operator torque (N m).
    pub torque: Vector3<f64>,
}

fn unit<R: Rng>(rng: &mut R) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

fn perpendicular(v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let p = w - v * v.dot(w);
    if p.norm() < 1e-6 {
        v.cross(&Vector3::x())
            .try_normalize(1e-9)
            .unwrap_or_else(|| v.cross(&Vector3::y()).normalize())
    } else {
        p.normalize()
    }
}

/// Draw a state of `kind`.
pub fn random_state<R: Rng>(
    rng: &mut R,
    robot: &Robot7,
    params: &GuidanceParams,
    kind: StateKind,
) -> IvfState {
    let mut q =
        Q7::from_fn(|i, _| rng.random_range(0.9 * robot.lower()[i]..0.9 * robot.upper()[i]));
    if kind == StateKind::NearSingular {
        let j = [1, 3, 5][rng.random_range(0..3)];
        q[j] = rng.random_range(-0.05..0.05);
    }
    if kind == StateKind::NearJointLimit {
        for _ in 0..rng.random_range(1..=2) {
            let j = rng.random_range(0..7);
            let margin = rng.random_range(1e-6..2e-4);
            q[j] = if rng.random_bool(0.5) {
                robot.upper()[j] - margin
            } else {
                robot.lower()[j] + margin
            };
        }
    }
    let mut kin = KinematicsData::new(robot);
    robot.forward_kinematics(&q, &mut kin);
    let p_e = kin.tcp.translation;
    let (dist, theta) = match kind {
        StateKind::NearTarget => (rng.random_range(1e-4..5e-3), rng.random_range(1e-3..0.05)),
        _ => (rng.random_range(0.05..0.5), rng.random_range(0.1..2.8)),
    };
    let eta = unit(rng);
    let p_g = p_e + eta * dist;
    let target = Target {
        position: p_g,
        rotation: so3::exp(&(unit(rng) * theta)) * kin.tcp.rotation,
    };
    // The cone axis makes angle `off` with the direction to the target: |e| = r exactly when
    // off equals the half-angle.
    let phi = params.cone_half_angle();
    let off = match kind {
        StateKind::NearBoundary => phi * rng.random_range(0.95..1.05),
        _ => rng.random_range(0.0..1.6 * phi),
    };
    let side = perpendicular(&eta, &unit(rng));
    let axis = eta * off.cos() + side * off.sin();
    let start = p_g - axis * (dist * off.cos() + rng.random_range(0.02..0.3));
    // A push mostly toward the target, sometimes outward from the cone, and a torque.
    let mag = rng.random_range(0.0..20.0);
    let dir = (eta * rng.random_range(-0.3..1.0) + unit(rng) * rng.random_range(0.0..0.8))
        .try_normalize(1e-9)
        .unwrap_or(eta);
    let force = dir * mag;
    let torque = unit(rng) * rng.random_range(0.0..1.5);
    IvfState {
        kind,
        q,
        start,
        target,
        force,
        torque,
    }
}

/// `n` states from `seed`, state `k` of kind `StateKind::ALL[k % 4]`.
pub fn random_states(
    seed: u64,
    n: usize,
    robot: &Robot7,
    params: &GuidanceParams,
) -> Vec<IvfState> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| random_state(&mut rng, robot, params, StateKind::ALL[k % 4]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivf_guidance::{Guidance, GuidanceState};

    #[test]
    fn near_boundary_states_are_near_the_boundary() {
        let robot = ivf_kinematics::kuka_lbr_med7_r800();
        let params = GuidanceParams::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let s = random_state(&mut rng, &robot, &params, StateKind::NearBoundary);
            let g = Guidance::new(params.clone(), &s.start, s.target).unwrap();
            let mut kin = KinematicsData::new(&robot);
            robot.forward_kinematics(&s.q, &mut kin);
            let f = g.frame(&mut GuidanceState::default(), &kin.tcp.translation);
            assert!(
                (f.dist_axis / f.radius - 1.0).abs() < 0.1,
                "{} vs {}",
                f.dist_axis,
                f.radius
            );
        }
    }
}
