//! `ivf experiment` draws the experiment figures; `ivf report` draws every figure whose inputs
//! exist, skips the others naming the command that makes them, refuses malformed inputs with exit
//! 2, and writes a report.html whose links all resolve.

use std::path::Path;
use std::process::Command;

fn ivf(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ivf"))
        .args(args)
        .output()
        .expect("the ivf binary runs")
}

/// Every `href="..."` and `src="..."` of the page, resolved against its folder, exists.
fn links_resolve(dir: &Path) -> usize {
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let mut n = 0;
    for attr in ["href=\"", "src=\""] {
        for (i, _) in html.match_indices(attr) {
            let rest = &html[i + attr.len()..];
            let target = &rest[..rest.find('"').unwrap()];
            assert!(
                dir.join(target).exists(),
                "report.html links to missing {target}"
            );
            n += 1;
        }
    }
    n
}

#[test]
fn experiment_and_report_draw_the_figures() {
    let out = std::env::temp_dir().join(format!("ivf-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    let r = ivf(&[
        "experiment",
        "paper",
        "--subjects",
        "2",
        "--trials",
        "1",
        "--out",
        o,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for f in [
        "fig4b.svg",
        "fig7.svg",
        "fig8.svg",
        "fig9.svg",
        "report.html",
    ] {
        assert!(out.join("figures").join(f).is_file(), "{f}");
    }
    // Inputs of the other two figures.
    std::fs::create_dir_all(out.join("latency")).unwrap();
    std::fs::write(
        out.join("latency/qp_analytic.hgrm"),
        "  Value Percentile TotalCount 1/(1-Percentile)\n\n  1.4 0.0 1 1.0\n  1.5 0.5 5 2.0\n  5.0 0.999 9 1000.0\n  9.0 1.0 10\n",
    )
    .unwrap();
    std::fs::create_dir_all(out.join("bench_problems")).unwrap();
    std::fs::write(
        out.join("bench_problems/results.csv"),
        "problem,solver,settings,runtime,found\nref/a,dense,default,1e-6,true\nref/a,clarabel,default,3e-5,True\nref/b,dense,default,2e-6,true\nref/b,clarabel,default,2e-5,false\n",
    )
    .unwrap();
    let figs = out.join("report");
    let r = ivf(&["report", "--from", o, "--out", figs.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for f in [
        "fig4b.svg",
        "fig7.svg",
        "fig8.svg",
        "fig9.svg",
        "solvers.svg",
        "latency.svg",
    ] {
        let svg = std::fs::read_to_string(figs.join(f)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}"
        );
    }
    assert!(links_resolve(&figs) >= 4);
    // A rerun is refused without --force; with it, PNG replaces the earlier report.
    let r = ivf(&["report", "--from", o, "--out", figs.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--force"));
    let r = ivf(&[
        "report",
        "--from",
        o,
        "--out",
        figs.to_str().unwrap(),
        "--format",
        "png",
        "--force",
    ]);
    if cfg!(feature = "png") {
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        assert!(figs.join("fig7.png").is_file() && !figs.join("fig7.svg").exists());
        assert!(links_resolve(&figs) >= 10);
    } else {
        // A build without the rasteriser says how to get it, and the old report stays whole.
        assert_eq!(r.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&r.stderr).contains("--features png"));
        assert!(figs.join("fig7.svg").is_file());
    }
    // The folder it reads is never its output, even with --force.
    let r = ivf(&["report", "--from", o, "--out", o, "--force"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("reads"));
    // A changed input: refused as changed; a malformed one (listed anew, as a forger would):
    // exit 2 naming the file and row.
    let malformed = "scheme,subject\nivf,x\n";
    std::fs::write(out.join("exp1/trials.csv"), malformed).unwrap();
    let report = || {
        ivf(&[
            "report",
            "--from",
            o,
            "--out",
            figs.to_str().unwrap(),
            "--force",
        ])
    };
    let r = report();
    assert_eq!(r.status.code(), Some(2));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("trials.csv: changed since its manifest"), "{e}");
    ivf_testkit::fs::relist(&out.join("exp1"), "trials.csv", malformed.as_bytes());
    let r = report();
    assert_eq!(r.status.code(), Some(2));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("trials.csv") && e.contains("row 1"), "{e}");
    // Missing inputs are skipped with the command that makes them.
    let empty = out.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let r = ivf(&[
        "report",
        "--from",
        empty.to_str().unwrap(),
        "--out",
        out.join("r2").to_str().unwrap(),
    ]);
    assert!(r.status.success());
    let s = String::from_utf8_lossy(&r.stdout);
    assert!(
        s.contains("skipped fig7.svg") && s.contains("ivf experiment exp1"),
        "{s}"
    );
    assert!(
        s.contains("skipped latency.svg") && s.contains("ivf latency"),
        "{s}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}
