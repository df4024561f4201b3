//! `report.html`: one page with every figure (SVG inlined, or PNG beside it), the summary
//! tables, links to the input files and the provenance of every input. No server, no scripts.

use super::{Collected, Format};
use ivf_results::Error;
use std::path::{Component, Path, PathBuf};

/// A table of the report.
pub struct Table {
    /// Heading (the file it came from).
    pub title: String,
    /// The file, for a link.
    pub source: PathBuf,
    body: Body,
}

enum Body {
    Text(String),
    Csv(Vec<String>, Vec<Vec<String>>),
}

/// Most rows shown of a CSV table (the link gives the whole file).
const MAX_ROWS: usize = 60;

impl Table {
    /// A preformatted text file (an experiment summary).
    pub fn text(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::input(format!("cannot read {}: {e}", path.display())))?;
        Ok(Self {
            title: path
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into(),
            source: path.to_path_buf(),
            body: Body::Text(text),
        })
    }

    /// A CSV file with a header.
    pub fn csv(path: &Path) -> Result<Self, Error> {
        let err = |e: csv::Error| {
            Error::input(format!("{}: not a readable CSV file: {e}", path.display()))
        };
        let mut r = csv::Reader::from_path(path).map_err(err)?;
        let header = r.headers().map_err(err)?.iter().map(String::from).collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            rows.push(rec.map_err(err)?.iter().map(String::from).collect());
        }
        Ok(Self {
            title: path
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into(),
            source: path.to_path_buf(),
            body: Body::Csv(header, rows),
        })
    }
}

/// A manifest's provenance fields.
pub fn manifest(path: &Path) -> Result<(String, serde_json::Value), Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("cannot read {}: {e}", path.display())))?;
    let v = serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{}: not JSON: {e}", path.display())))?;
    Ok((path.display().to_string(), v))
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `target` relative to the folder `base` (both made absolute first).
pub fn relative(target: &Path, base: &Path) -> PathBuf {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let norm = |p: PathBuf| -> Vec<std::ffi::OsString> {
        let mut out = Vec::new();
        for c in p.components() {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::CurDir => {}
                other => out.push(other.as_os_str().to_os_string()),
            }
        }
        out
    };
    let (t, b) = (norm(abs(target)), norm(abs(base)));
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut rel = PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    rel
}

/// The page.
pub fn page(c: &Collected, _from: &Path, out: &Path, format: Format) -> String {
    let link = |p: &Path| {
        let r = relative(p, out);
        format!(
            "<a href=\"{}\">{}</a>",
            esc(&r.to_string_lossy()),
            esc(&p.display().to_string())
        )
    };
    let mut h = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>I-VF workbench report</title>\n\
         <style>body{font-family:sans-serif;max-width:1240px;margin:2em auto;padding:0 1em}\
         figure{margin:2em 0}figcaption{color:#333;max-width:1000px}pre{background:#f6f6f6;padding:1em;overflow-x:auto}\
         table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}\
         .wide{overflow-x:auto}</style></head><body>\n<h1>I-VF workbench report</h1>\n\
         <p>Simulated operators on kinematic robot models, not human subjects: the paper's values are drawn as reference marks, not as targets.</p>\n",
    );
    h += "<h2>Figures</h2>\n";
    for f in &c.figures {
        h += &format!(
            "<figure id=\"{}\"><h3>{}</h3>\n",
            esc(&f.file),
            esc(&f.title)
        );
        match format {
            Format::Svg => h += &f.svg,
            Format::Png => {
                h += &format!(
                    "<img src=\"{}\" alt=\"{}\">",
                    esc(&f.file.replace(".svg", ".png")),
                    esc(&f.title)
                )
            }
        }
        h += &format!("\n<figcaption>{}</figcaption></figure>\n", esc(&f.caption));
    }
    if !c.skipped.is_empty() {
        h += "<h2>Not drawn</h2>\n<ul>\n";
        for (f, why) in &c.skipped {
            h += &format!("<li>{}: {}</li>\n", esc(f), esc(why));
        }
        h += "</ul>\n";
    }
    h += "<h2>Tables</h2>\n";
    for t in &c.tables {
        h += &format!("<h3>{}</h3>\n<p>{}</p>\n", esc(&t.title), link(&t.source));
        match &t.body {
            Body::Text(s) => h += &format!("<pre>{}</pre>\n", esc(s)),
            Body::Csv(head, rows) => {
                h += "<div class=\"wide\"><table><tr>";
                for x in head {
                    h += &format!("<th>{}</th>", esc(x));
                }
                h += "</tr>\n";
                for r in rows.iter().take(MAX_ROWS) {
                    h += "<tr>";
                    for x in r {
                        h += &format!("<td>{}</td>", esc(x));
                    }
                    h += "</tr>\n";
                }
                h += "</table></div>\n";
                if rows.len() > MAX_ROWS {
                    h += &format!("<p>{} of {} rows shown.</p>\n", MAX_ROWS, rows.len());
                }
            }
        }
    }
    h += "<h2>Provenance</h2>\n<table><tr><th>manifest</th><th>commit</th><th>seed</th><th>machine</th><th>command</th></tr>\n";
    for (file, m) in &c.provenance {
        let get = |k: &str| {
            m.get(k)
                .map(|v| v.to_string().trim_matches('"').to_string())
                .unwrap_or_default()
        };
        h += &format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            link(Path::new(file)),
            esc(&get("commit")),
            esc(&get("seed")),
            esc(&get("machine")),
            esc(&get("command"))
        );
    }
    h += &format!(
        "</table>\n<p>Report drawn by ivf {} (commit {}).</p>\n</body></html>\n",
        env!("CARGO_PKG_VERSION"),
        ivf_results::provenance::COMMIT
    );
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_out_of_the_base() {
        assert_eq!(
            relative(Path::new("/a/b/c.csv"), Path::new("/a/b/figs")),
            PathBuf::from("../c.csv")
        );
        assert_eq!(
            relative(Path::new("/a/x/c.csv"), Path::new("/a/b")),
            PathBuf::from("../x/c.csv")
        );
        assert_eq!(esc("<a&\"b\">"), "&lt;a&amp;&quot;b&quot;&gt;");
    }
}
