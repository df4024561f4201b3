//! The conical fixture and the guidance frame `(eta_g, delta, h)`, eq. (1).

use nalgebra::{Matrix3, Vector3};

/// Distance (m) below which the TCP is taken to be at the target and `eta_g` keeps its
/// previous direction (numerical, not physical: far below any positioning accuracy).
pub const AT_TARGET: f64 = 1e-9;

/// A cone with apex at the target, axis from the fixture's start point to the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// Apex: the target position `p_g`.
    pub apex: Vector3<f64>,
    /// Unit axis `a = (p_g - p_i)/|p_g - p_i|`.
    pub axis: Vector3<f64>,
    /// `tan(phi)` of the half-angle.
    pub tan_half_angle: f64,
}

/// The cone could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConeError {
    /// Start and target coincide, so the axis is undefined.
    #[error("fixture start {start:?} is {dist:.3e} m from the target: the cone axis is undefined (need > 1e-6 m)")]
    StartAtTarget {
        /// The start point.
        start: [f64; 3],
        /// Its distance to the target.
        dist: f64,
    },
}

impl Cone {
    /// The fixture created with the TCP at `start` (`p_i`) and the target at `apex` (`p_g`).
    pub fn new(
        start: &Vector3<f64>,
        apex: &Vector3<f64>,
        half_angle: f64,
    ) -> Result<Self, ConeError> {
        let d = apex - start;
        let dist = d.norm();
        if dist.is_nan() || dist <= 1e-6 {
            return Err(ConeError::StartAtTarget {
                start: (*start).into(),
                dist,
            });
        }
        Ok(Self {
            apex: *apex,
            axis: d / dist,
            tan_half_angle: half_angle.tan(),
        })
    }
}

/// The guidance frame and the cone geometry at one TCP position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidanceFrame {
    /// Preferred direction `eta_g`, toward the target.
    pub eta: Vector3<f64>,
    /// Advisable direction `delta`, orthogonal to `eta_g`, toward the axis.
    pub delta: Vector3<f64>,
    /// Allowed direction `h = eta_g x delta`.
    pub h: Vector3<f64>,
    /// Cone radius `r = max(s, 0) tan(phi)` at the TCP's axial position.
    pub radius: f64,
    /// `e = (I - a a^T)(p_g - p_e)`, from the TCP to the axis.
    pub e: Vector3<f64>,
    /// `|e|`, the distance to the axis.
    pub dist_axis: f64,
    /// `|p_g - p_e|`, the distance to the target.
    pub dist_target: f64,
}

impl GuidanceFrame {
    /// `R_vf = [eta delta h]` (columns): the guidance frame's axes in base coordinates.
    pub fn rotation(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[self.eta, self.delta, self.h])
    }

    /// Evaluate eq. (1) at `p_e`. `previous` is the last step's frame, used where the formula is
    /// undefined or turns too fast (on the axis within `axis_hold_radius`, at the target), so the
    /// frame never flips between two nearby steps and never becomes NaN.
    pub fn evaluate(
        cone: &Cone,
        p_e: &Vector3<f64>,
        previous: Option<&GuidanceFrame>,
        axis_hold_radius: f64,
    ) -> Self {
        let to_target = cone.apex - p_e;
        let dist_target = to_target.norm();
        let s = cone.axis.dot(&to_target);
        let radius = s.max(0.0) * cone.tan_half_angle;
        let e = to_target - cone.axis * s;
        let dist_axis = e.norm();

        let eta = if dist_target > AT_TARGET {
            to_target / dist_target
        } else {
            previous.map_or(cone.axis, |f| f.eta)
        };
        // delta = eta x (e/|e| x eta) is e/|e| with its eta component removed, normalised.
        let from_e = (dist_axis > axis_hold_radius && dist_axis > 0.0)
            .then(|| orthonormal_part(&(e / dist_axis), &eta))
            .flatten();
        let delta = from_e
            .or_else(|| previous.and_then(|f| orthonormal_part(&f.delta, &eta)))
            .unwrap_or_else(|| fallback_orthogonal(&eta));
        let h = eta.cross(&delta);
        Self {
            eta,
            delta,
            h,
            radius,
            e,
            dist_axis,
            dist_target,
        }
    }
}

/// `v` with its component along unit `n` removed, normalised; `None` if (nearly) parallel.
fn orthonormal_part(v: &Vector3<f64>, n: &Vector3<f64>) -> Option<Vector3<f64>> {
    let w = v - n * n.dot(v);
    let len = w.norm();
    (len > 1e-6).then(|| w / len)
}

/// A deterministic unit vector orthogonal to `n`: the base axis least aligned with `n`, made
/// orthogonal.
fn fallback_orthogonal(n: &Vector3<f64>) -> Vector3<f64> {
    let a = n.abs();
    let pick = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    orthonormal_part(&pick, n).expect("the least-aligned base axis is never parallel")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cone() -> Cone {
        Cone::new(
            &Vector3::new(0.5, 0.0, 0.6),
            &Vector3::new(0.5, 0.3, 0.4),
            15f64.to_radians(),
        )
        .unwrap()
    }

    fn assert_orthonormal(f: &GuidanceFrame) {
        let r = f.rotation();
        assert!(
            (r.transpose() * r - Matrix3::identity()).amax() < 1e-12,
            "{r}"
        );
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn delta_points_to_the_axis() {
        let c = cone();
        let p = c.apex - c.axis * 0.2 + Vector3::new(0.03, 0.0, 0.0);
        let f = GuidanceFrame::evaluate(&c, &p, None, 1e-4);
        assert_orthonormal(&f);
        assert!((f.radius - 0.2 * 15f64.to_radians().tan()).abs() < 1e-12);
        assert!((f.dist_axis - 0.03).abs() < 1e-12);
        assert!(f.delta.dot(&f.e) > 0.0);
        assert!(f.delta.dot(&f.eta).abs() < 1e-12);
    }

    #[test]
    fn finite_on_the_axis_and_at_the_target() {
        let c = cone();
        for p in [
            c.apex - c.axis * 0.1,
            c.apex,
            c.apex + c.axis * 1e-12,
            c.apex + c.axis * 0.1,
        ] {
            let f = GuidanceFrame::evaluate(&c, &p, None, 1e-4);
            assert_orthonormal(&f);
            let again = GuidanceFrame::evaluate(&c, &p, Some(&f), 1e-4);
            assert_orthonormal(&again);
        }
    }

    #[test]
    fn no_flip_when_crossing_the_axis_in_micrometre_steps() {
        let c = cone();
        let side = c.axis.cross(&Vector3::z()).normalize();
        let mut prev: Option<GuidanceFrame> = None;
        // From 50 um on one side of the axis to 50 um on the other, 2 um a step.
        for k in 0..=50 {
            let off = -50e-6 + 2e-6 * k as f64;
            let p = c.apex - c.axis * 0.2 + side * off;
            let f = GuidanceFrame::evaluate(&c, &p, prev.as_ref(), 1e-4);
            assert_orthonormal(&f);
            if let Some(q) = prev {
                assert!(f.delta.dot(&q.delta) > 0.999, "step {k}: delta turned");
                assert!(f.h.dot(&q.h) > 0.999, "step {k}: h turned");
            }
            prev = Some(f);
        }
    }

    #[test]
    fn eq_1_values_at_a_point_inside_the_cone() {
        let c = cone();
        assert!((c.axis - Vector3::new(0.0, 0.3, -0.2) / 0.13f64.sqrt()).amax() < 1e-15);
        assert!((c.tan_half_angle - 15f64.to_radians().tan()).abs() < 1e-15);
        let p = Vector3::new(0.52, 0.1, 0.5);
        let f = GuidanceFrame::evaluate(&c, &p, None, 1e-4);
        let to_target = c.apex - p;
        let s = c.axis.dot(&to_target);
        let e = to_target - c.axis * s;
        assert!((f.dist_target - to_target.norm()).abs() < 1e-15);
        assert!((f.eta - to_target / to_target.norm()).amax() < 1e-15);
        assert!((f.e - e).amax() < 1e-15 && (f.dist_axis - e.norm()).abs() < 1e-15);
        assert!((f.radius - s * c.tan_half_angle).abs() < 1e-15);
        // delta: e/|e| without its eta component, normalised; h = eta x delta.
        let w = e / e.norm() - f.eta * f.eta.dot(&(e / e.norm()));
        assert!((f.delta - w / w.norm()).amax() < 1e-12);
        assert!((f.h - f.eta.cross(&f.delta)).amax() < 1e-15);
        // Beyond the apex the radius is zero.
        let past = GuidanceFrame::evaluate(&c, &(c.apex + c.axis * 0.05), None, 1e-4);
        assert_eq!(past.radius, 0.0);
        assert!((past.eta + c.axis).amax() < 1e-12);
    }

    #[test]
    fn held_directions_at_the_target_and_on_the_axis() {
        let c = cone();
        let off = GuidanceFrame::evaluate(&c, &Vector3::new(0.52, 0.1, 0.5), None, 1e-4);
        // At the target: eta is the previous one, or the axis without one.
        let at = GuidanceFrame::evaluate(&c, &c.apex, Some(&off), 1e-4);
        assert_eq!(at.eta, off.eta);
        assert!((at.delta - off.delta).amax() < 1e-12);
        assert_eq!(GuidanceFrame::evaluate(&c, &c.apex, None, 1e-4).eta, c.axis);
        // Within the hold radius of the axis: the previous delta, made orthogonal to eta.
        let side = c.axis.cross(&Vector3::x()).normalize();
        let p = c.apex - c.axis * 0.2 + side * 5e-5;
        let held = GuidanceFrame::evaluate(&c, &p, Some(&off), 1e-4);
        let w = off.delta - held.eta * held.eta.dot(&off.delta);
        assert!((held.delta - w / w.norm()).amax() < 1e-12);
        // Outside the hold radius, e decides even with a previous frame.
        let own = GuidanceFrame::evaluate(&c, &p, Some(&off), 1e-5);
        assert!(own.delta.dot(&side) < -0.999, "delta points to the axis");
        // On the axis without a previous frame: the base axis least aligned with eta.
        let on = GuidanceFrame::evaluate(&c, &(c.apex - c.axis * 0.2), None, 1e-4);
        assert!((on.delta - Vector3::x()).amax() < 1e-12, "{}", on.delta);
    }

    #[test]
    fn the_fallback_is_the_least_aligned_base_axis() {
        let cases = [
            (Vector3::new(1.0, 0.0, 0.0), Vector3::y()),
            (Vector3::new(0.0, 1.0, 0.0), Vector3::x()),
            (Vector3::new(0.0, 0.0, 1.0), Vector3::x()),
            (Vector3::new(0.9, 0.1, 0.3), Vector3::y()),
            (Vector3::new(0.2, 0.9, 0.1), Vector3::z()),
            (Vector3::new(0.1, 0.2, 0.9), Vector3::x()),
        ];
        for (n, pick) in cases {
            let n = n.normalize();
            let got = fallback_orthogonal(&n);
            let w = pick - n * n.dot(&pick);
            assert!((got - w / w.norm()).amax() < 1e-15, "{n}: {got}");
        }
        assert_eq!(orthonormal_part(&Vector3::x(), &Vector3::x()), None);
        let v = orthonormal_part(&Vector3::new(1.0, 1.0, 0.0), &Vector3::x()).unwrap();
        assert!((v - Vector3::y()).amax() < 1e-15);
    }

    #[test]
    fn a_nan_start_is_an_error() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        assert!(Cone::new(&Vector3::new(f64::NAN, 0.0, 0.0), &p, 0.2).is_err());
    }

    #[test]
    fn start_at_target_is_an_error() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        let e = Cone::new(&p, &p, 0.2).unwrap_err();
        assert_eq!(
            e,
            ConeError::StartAtTarget {
                start: [0.1, 0.2, 0.3],
                dist: 0.0
            }
        );
        let near = p + Vector3::new(1e-7, 0.0, 0.0);
        assert!(
            matches!(Cone::new(&near, &p, 0.2), Err(ConeError::StartAtTarget { dist, .. }) if dist < 1e-6)
        );
        assert!(Cone::new(&(p + Vector3::new(1e-5, 0.0, 0.0)), &p, 0.2).is_ok());
    }
}
