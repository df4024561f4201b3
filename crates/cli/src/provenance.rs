//! Where a result came from: the commit the binary was built from and the machine it ran on.

/// The commit of this binary (`-dirty` if built from a modified work tree; `unknown` outside git).
pub const COMMIT: &str = env!("IVF_COMMIT");

/// The machine: CPU model (from `/proc/cpuinfo` where it exists) and logical core count.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu} ({cores} cores)")
}
