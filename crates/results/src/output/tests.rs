use super::*;

/// A scratch folder of its own per test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ivf-harness-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d.canonicalize().unwrap()
}

fn prov() -> Provenance {
    Provenance {
        command: vec!["ivf".into(), "test".into()],
        commit: "c0ffee".into(),
        machine: "test machine".into(),
    }
}

fn opts(force: bool) -> OutputOptions<'static> {
    OutputOptions::new("test", force)
}

/// Write an output of ours with `files` into `out`.
fn ours(out: &Path, files: &[(&str, &str)], force: bool) -> Result<Finished> {
    let o = OutputDir::create(out, &opts(force))?;
    for (name, text) in files {
        if let Some(p) = Path::new(name)
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
        {
            o.create_dir(p.to_str().unwrap())?;
        }
        o.write(name, text)?;
    }
    o.finish(&prov(), &Seeded { seed: 7 })
}

/// The details of the test's outputs.
#[derive(serde::Serialize, serde::Deserialize)]
struct Seeded {
    seed: u64,
}

impl crate::manifest::Details for Seeded {
    const SCHEMA: &'static str = "ivf-test/1";
}

/// Names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_new_folder_is_written_whole_with_its_listing() {
    let d = scratch("new");
    let out = d.join("res");
    ours(&out, &[("a.csv", "x,y\n"), ("sub/b.txt", "b")], false).unwrap();
    assert_eq!(names(&out), ["a.csv", "manifest.json", "sub"]);
    let (kind, listed) = read_manifest(&out).unwrap();
    assert_eq!(kind, "test");
    let paths: Vec<&str> = listed.iter().map(|l| l.path.as_str()).collect();
    assert_eq!(paths, ["a.csv", "sub/b.txt"]);
    assert_eq!(listed[0].bytes, 4);
    let m = std::fs::read_to_string(out.join(MANIFEST)).unwrap();
    assert!(m.contains("\"seed\": 7") && m.contains("c0ffee"), "{m}");
    let typed = crate::manifest::Manifest::<Seeded>::read(&out).unwrap();
    assert_eq!((typed.details.seed, typed.listing), (7, listed));
    // Only the output is left beside it: no staging folder, no lock file.
    assert_eq!(names(&d), ["res"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_non_empty_folder_needs_force_and_force_replaces_only_ours() {
    let d = scratch("force");
    let out = d.join("res");
    ours(&out, &[("old.csv", "old"), ("t/old.csv", "o")], false).unwrap();
    let e = ours(&out, &[("new.csv", "new")], false).unwrap_err();
    assert!(
        e.to_string().contains("--force") && e.exit_code() == 2,
        "{e}"
    );
    assert!(out.join("old.csv").exists());
    let f = ours(&out, &[("new.csv", "new")], true).unwrap();
    assert!(f.replaced && f.left.is_empty(), "{f:?}");
    assert_eq!(names(&out), ["manifest.json", "new.csv"]);
    assert_eq!(names(&d), ["res"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_file_we_did_not_write_is_never_deleted_even_with_force() {
    let d = scratch("foreign");
    let out = d.join("res");
    ours(&out, &[("a.csv", "a")], false).unwrap();
    std::fs::write(out.join("thesis.tex"), "my thesis").unwrap();
    let e = ours(&out, &[("b.csv", "b")], true).unwrap_err();
    assert!(e.to_string().contains("thesis.tex"), "{e}");
    assert_eq!(
        std::fs::read_to_string(out.join("thesis.tex")).unwrap(),
        "my thesis"
    );
    // A folder of somebody else's (no manifest of ours) is refused as well.
    let theirs = d.join("theirs");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::write(theirs.join("data.txt"), "data").unwrap();
    let e = ours(&theirs, &[("b.csv", "b")], true).unwrap_err();
    assert!(e.to_string().contains("not an output of ivf"), "{e}");
    assert_eq!(
        std::fs::read_to_string(theirs.join("data.txt")).unwrap(),
        "data"
    );
    // A manifest that merely mentions our format does not make the folder ours.
    std::fs::write(theirs.join(MANIFEST), "{\"kind\": \"ivf-report\"}").unwrap();
    assert!(ours(&theirs, &[("b.csv", "b")], true).is_err());
    assert!(theirs.join("data.txt").exists());
    assert_eq!(names(&d), ["res", "theirs"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_listed_file_that_changed_is_left_and_named() {
    let d = scratch("changed");
    let out = d.join("res");
    ours(&out, &[("a.csv", "a"), ("b.csv", "b")], false).unwrap();
    std::fs::write(out.join("b.csv"), "edited by hand").unwrap();
    let e = ours(&out, &[("c.csv", "c")], true).unwrap_err();
    assert!(
        e.to_string().contains("b.csv") && e.to_string().contains("changed"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("b.csv")).unwrap(),
        "edited by hand"
    );
    assert!(out.join("a.csv").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn force_replaces_only_an_output_of_the_same_command() {
    let d = scratch("kind");
    let out = d.join("res");
    ours(&out, &[("a.csv", "a")], false).unwrap();
    let o = OutputDir::create(&out, &OutputOptions::new("latency", true));
    let e = o.err().unwrap().to_string();
    assert!(e.contains("ivf test") && e.contains("ivf latency"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn folders_that_hold_other_things_are_never_replaced() {
    let d = scratch("protected");
    for bad in [
        Path::new("/"),
        Path::new("."),
        Path::new(".."),
        Path::new(""),
    ] {
        assert!(
            OutputDir::create(bad, &opts(true)).is_err(),
            "{}",
            bad.display()
        );
    }
    // An input folder and every folder holding it.
    let from = d.join("results");
    std::fs::create_dir_all(from.join("exp1")).unwrap();
    for out in [from.clone(), d.clone(), from.join("exp1").join("..")] {
        let e = OutputDir::create(&out, &opts(true).protecting(&from));
        assert!(e.is_err(), "{}", out.display());
    }
    // A repository.
    let repo = d.join("repo");
    std::fs::create_dir_all(repo.join(".git")).unwrap();
    let e = OutputDir::create(&repo, &opts(true)).err().unwrap();
    assert!(e.to_string().contains(".git"), "{e}");
    // Anything that is not a folder, left as it was.
    let file = d.join("file.csv");
    std::fs::write(&file, "keep").unwrap();
    let e = OutputDir::create(&file, &opts(true)).err().unwrap();
    assert!(e.to_string().contains("not a folder"), "{e}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    let fifo = d.join("fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    assert!(OutputDir::create(&fifo, &opts(true)).is_err());
    assert!(fifo.symlink_metadata().unwrap().file_type().is_fifo());
    assert!(OutputDir::create(Path::new("/dev/null"), &opts(true)).is_err());
    let _ = std::fs::remove_dir_all(&d);
}

use std::os::unix::fs::FileTypeExt;

#[test]
fn a_second_writer_of_the_same_folder_is_refused() {
    let d = scratch("lock");
    let out = d.join("res");
    let first = OutputDir::create(&out, &opts(false)).unwrap();
    let e = OutputDir::create(&out, &opts(true)).err().unwrap();
    assert!(e.to_string().contains("another ivf run"), "{e}");
    first.write("a.csv", "a").unwrap();
    first
        .finish(&prov(), &crate::manifest::NoDetails {})
        .unwrap();
    assert_eq!(names(&d), ["res"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_unfinished_folder_leaves_nothing() {
    let d = scratch("abort");
    let out = d.join("res");
    {
        let o = OutputDir::create(&out, &opts(false)).unwrap();
        o.write("half.csv", "a\n").unwrap();
    }
    assert!(!out.exists());
    assert!(names(&d).is_empty(), "{:?}", names(&d));
    let _ = std::fs::remove_dir_all(&d);
}

/// The folder holds exactly the set `files` with our manifest.
fn holds(out: &Path, files: &[(&str, &str)]) -> bool {
    let Some((_, listed)) = read_manifest(out) else {
        return false;
    };
    let mut want: Vec<&str> = files.iter().map(|f| f.0).collect();
    want.push(MANIFEST);
    want.sort();
    names(out) == want
        && listed.len() == files.len()
        && files
            .iter()
            .all(|(n, t)| std::fs::read_to_string(out.join(n)).is_ok_and(|s| s == *t))
}

#[test]
fn a_run_killed_at_any_step_leaves_the_old_set_or_the_new_set() {
    let old = [("a.csv", "old a"), ("b.csv", "old b")];
    let new = [("a.csv", "new a"), ("c.csv", "new c")];
    for stop in [
        FinishStep::Manifest,
        FinishStep::Unmarked,
        FinishStep::Swapped,
        FinishStep::Cleaned,
    ] {
        let d = scratch(&format!("kill-{stop:?}"));
        let out = d.join("res");
        ours(&out, &old, false).unwrap();
        std::fs::write(d.join("mine.txt"), "user file").unwrap();
        let o = OutputDir::create(&out, &opts(true)).unwrap();
        for (n, t) in new {
            o.write(n, t).unwrap();
        }
        o.finish_until(&prov(), &crate::manifest::NoDetails {}, Some(stop))
            .unwrap();
        let (is_old, is_new) = (holds(&out, &old), holds(&out, &new));
        assert!(is_old != is_new, "{stop:?}: {:?}", names(&out));
        assert_eq!(is_new, stop >= FinishStep::Swapped, "{stop:?}");
        // The next run cleans what the dead one left and writes its set whole.
        let again = [("z.csv", "z")];
        ours(&out, &again, true).unwrap();
        assert!(holds(&out, &again), "{stop:?}");
        assert_eq!(names(&d), ["mine.txt", "res"], "{stop:?}");
        assert_eq!(
            std::fs::read_to_string(d.join("mine.txt")).unwrap(),
            "user file"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn a_run_killed_while_it_removes_a_dead_runs_folder_leaves_it_recognisable() {
    let d = scratch("staged");
    let out = d.join("res");
    // Five entries beside the marker: three files, two folders.
    for stop in 0..5 {
        // A dead run's staged folder: the marker and a few files in two folders.
        let stage = d.join(".res.ivf-partial-4242");
        std::fs::create_dir_all(stage.join("sub/deeper")).unwrap();
        File::create(stage.join(STAGING_MARKER)).unwrap();
        for f in ["a.csv", "sub/b.csv", "sub/deeper/c.csv"] {
            std::fs::write(stage.join(f), "x").unwrap();
        }
        // Killed after `stop` removals: the marker is still there.
        remove_staged_until(&stage, Some(stop)).unwrap();
        assert!(stage.join(STAGING_MARKER).is_file(), "stop {stop}");
        // The next run knows the folder as ours and removes it whole.
        ours(&out, &[("r.txt", "1")], true).unwrap();
        assert!(stage.symlink_metadata().is_err(), "stop {stop}");
    }
}

#[test]
fn a_stale_folder_that_is_not_ours_is_left() {
    let d = scratch("stale");
    let out = d.join("res");
    let look_alike = d.join(".res.ivf-partial-123");
    std::fs::create_dir(&look_alike).unwrap();
    std::fs::write(look_alike.join("keep.txt"), "k").unwrap();
    ours(&out, &[("a.csv", "a")], false).unwrap();
    assert!(look_alike.join("keep.txt").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn write_errors_are_io_errors_with_the_path() {
    let d = scratch("io");
    let out = d.join("res");
    let o = OutputDir::create(&out, &opts(false)).unwrap();
    let e = o.write("no/such/folder.csv", "x").unwrap_err();
    assert_eq!(e.exit_code(), 1, "{e}");
    assert!(e.to_string().contains("folder.csv"), "{e}");
    drop(o);
    let _ = std::fs::remove_dir_all(&d);
}
