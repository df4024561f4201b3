//! Where a result came from: the commit the binary was built from and the machine it ran on.

/// The commit of this binary (`-dirty` if built from a modified work tree; `unknown` outside git).
pub const COMMIT: &str = env!("IVF_COMMIT");

pub use ivf_sim::provenance::machine;
