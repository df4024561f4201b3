//! Test fixtures of the crate: a trial row and a run's design with made-up values.

use crate::claim::{Claim, Expect};
use crate::design::Design;
use crate::row::{StepTiming, TrialRow};
use ivf_control::{Backend, Scheme};

/// A successful trial of `scheme` that took `time_s`, with plausible values elsewhere.
pub fn metrics(scheme: Scheme, time_s: f64) -> TrialRow {
    TrialRow {
        scheme,
        backend: Backend::QP_GOLDFARB_IDNANI,
        subject: 0,
        trial: 0,
        seed: 0,
        success: true,
        timed_out: false,
        time_s,
        position_error_mm: 1.0,
        orientation_error_deg: 1.0,
        path_length_m: 0.5,
        energy_j: 1.0,
        effort_force_ns: 10.0,
        effort_torque_nms: 1.0,
        energy_approach_j: 1.0,
        energy_contact_j: 0.0,
        energy_in_place_j: 0.0,
        rotation_to_do_at_50_deg: 30.0,
        rotation_to_do_at_90_deg: 5.0,
        infeasible_steps: 0,
        contact_phase_s: 0.0,
        contact_timed_out: false,
        time_after_contact_s: time_s,
        energy_after_contact_j: 1.0,
        work_per_metre_j_per_m: 2.0,
        beta_term_speed_mm_s: f64::NAN,
        mode_switches: 0,
        beta_last10_mean_deg: 80.0,
        beta_last10_sd_deg: 5.0,
        beta_approach_mean_deg: 85.0,
        beta_approach_abs_dev_deg: 5.0,
        beta_approach_samples_excluded: 0,
        beta_initial_deg: 54.0,
        max_cone_violation_mm: 0.0,
        joint_clipping_steps: 0,
        solver_failures: 0,
        tcp_limited_steps: 0,
        timing: StepTiming::default(),
    }
}

/// A design of two subjects and one trial over `schemes`, with one time claim (S-VF longer).
pub fn design(schemes: &[Scheme]) -> Design {
    Design {
        name: "made-up".into(),
        description: "a made-up run".into(),
        subjects: 2,
        trials: 1,
        seed: 7,
        schemes: schemes.to_vec(),
        timeout_s: 60.0,
        claims: vec![claim(Expect::Higher)],
        paper: vec!["S-VF takes longer".into()],
        settings: vec!["settings line".into()],
    }
}

/// "S-VF takes longer" on `time_s`, expecting `expect` (a 10 % margin for equivalence).
pub fn claim(expect: Expect) -> Claim {
    Claim {
        paper: "S-VF takes longer".into(),
        metric: "time_s".into(),
        scheme: Scheme::Svf,
        against: Some(Scheme::Ivf),
        expect,
        margin: (expect == Expect::Equivalent).then_some(0.1),
        range: None,
        ratio: (expect == Expect::Ratio).then_some(1.5),
        tolerance: (expect == Expect::Ratio).then_some(0.2),
        outside_model: None,
    }
}
