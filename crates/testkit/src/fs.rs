//! Folders in tests: a copy of a tree, a snapshot of everything under a folder but one
//! sub-folder (to assert that a command wrote nothing outside the folder it was given), and a
//! file's entry in its folder's manifest brought up to date (as a forger would).

use std::path::{Path, PathBuf};

/// Copy the folders and regular files under `from` to `to` (links and others left out).
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = e.file_type().unwrap();
        if t.is_dir() {
            copy_tree(&e.path(), &to.join(e.file_name()));
        } else if t.is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// One entry of a [`snapshot`]: its path, what it is (`file`, `folder`, `link TARGET`, `other`)
/// and a file's bytes.
pub type Entry = (PathBuf, String, Vec<u8>);

/// Every entry under `root` but `skip` and what is below it, sorted; links are not followed.
pub fn snapshot(root: &Path, skip: &Path) -> Vec<Entry> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.starts_with(skip) {
                continue;
            }
            let m = p.symlink_metadata().unwrap();
            if m.file_type().is_symlink() {
                let to = std::fs::read_link(&p).unwrap();
                out.push((p, format!("link {}", to.display()), Vec::new()));
            } else if m.is_dir() {
                out.push((p.clone(), "folder".into(), Vec::new()));
                stack.push(p);
            } else if m.is_file() {
                let bytes = std::fs::read(&p).unwrap();
                out.push((p, "file".into(), bytes));
            } else {
                out.push((p, "other".into(), Vec::new()));
            }
        }
    }
    out.sort();
    out
}

/// Write `text` to `dir/file` and update its entry in `dir/manifest.json` (size and SHA-256),
/// as a forger would: what a test then checks is the content, not only the hash.
pub fn relist(dir: &Path, file: &str, text: &[u8]) {
    use sha2::{Digest, Sha256};
    std::fs::write(dir.join(file), text).unwrap();
    let m = dir.join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    let mut found = false;
    for l in manifest["listing"].as_array_mut().unwrap() {
        if l["path"] == file {
            l["bytes"] = text.len().into();
            l["sha256"] = Sha256::digest(text)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect::<String>()
                .into();
            found = true;
        }
    }
    assert!(found, "{file} is not listed in {}", m.display());
    std::fs::write(&m, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_snapshot_sees_every_change_outside_the_skipped_folder() {
        let root = std::env::temp_dir().join(format!("ivf-testkit-fs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("in/deep")).unwrap();
        std::fs::create_dir_all(root.join("out")).unwrap();
        std::fs::write(root.join("out/a"), "1").unwrap();
        let before = snapshot(&root, &root.join("in"));
        std::fs::write(root.join("in/deep/b"), "2").unwrap();
        assert_eq!(snapshot(&root, &root.join("in")), before);
        std::fs::write(root.join("out/a"), "2").unwrap();
        assert_ne!(snapshot(&root, &root.join("in")), before);
        copy_tree(&root.join("in"), &root.join("copy"));
        assert_eq!(std::fs::read(root.join("copy/deep/b")).unwrap(), b"2");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
