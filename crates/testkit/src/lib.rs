//! Test support for the I-VF workbench, kept out of the product crates (a dev-dependency only):
//! random strictly convex QPs ([`qp`]), a counting global allocator for no-allocation tests
//! ([`alloc`]), folder copies and snapshots ([`fs`]), the module graph of a crate's sources and its cycles ([`modules`]) and text mutations for parser fuzzing. The random I-VF states are a workload of
//! the harness (`ivf_harness::states`).
//!
//! It depends on the crates below the controller only (kinematics, guidance, qp), so that any
//! crate's tests can use it.

pub mod alloc;
pub mod fs;
pub mod modules;
pub mod qp;

/// Text mutations for parser fuzzing: `text` with the byte at `at` (modulo the length) replaced
/// by `with`, or with `insert` put there; kept valid UTF-8 (invalid sequences become U+FFFD).
pub fn mutate(text: &str, at: usize, with: u8, insert: Option<&str>) -> String {
    let mut b = text.as_bytes().to_vec();
    if b.is_empty() {
        return insert.unwrap_or("").to_string();
    }
    let i = at % b.len();
    match insert {
        Some(s) => {
            let tail = b.split_off(i);
            b.extend_from_slice(s.as_bytes());
            b.extend(tail);
        }
        None => b[i] = with,
    }
    String::from_utf8_lossy(&b).into_owned()
}
