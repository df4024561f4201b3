//! Test support for the I-VF workbench, kept out of the product crates: the one generator of
//! random I-VF states ([`states`]), random strictly convex QPs ([`qp`]) and a counting global
//! allocator for no-allocation tests ([`alloc`]).
//!
//! It depends on the crates below the controller only (kinematics, guidance, qp), so that any
//! crate's integration tests, benchmarks and the problem exporter can use it.

pub mod alloc;
pub mod qp;
pub mod states;

pub use states::{random_state, random_states, IvfState, StateKind};
