//! Where a result came from: the commit the binary was built from and the machine it ran on.

/// The commit of this build (`-dirty` if built from a modified work tree; `unknown` outside git).
pub const COMMIT: &str = env!("IVF_COMMIT");

pub use ivf_sim::provenance::{cpu_model, machine};

/// The version with its commit, as `ivf --version` prints it.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("IVF_COMMIT"),
    ")"
);
