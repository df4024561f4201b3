//! Where a result came from: the commit the binary was built from and the machine it ran on.

/// The commit of this build (`-dirty` if built from a modified work tree; `unknown` outside git).
pub const COMMIT: &str = env!("IVF_COMMIT");

/// The version with its commit, as `ivf --version` prints it.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("IVF_COMMIT"),
    ")"
);

/// The CPU model (from `/proc/cpuinfo` where it exists, else the architecture).
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// CPU model and the logical cores this process may use.
pub fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{} ({cores} cores)", cpu_model())
}
