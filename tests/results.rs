//! `windswarm results --check`: the committed tables equal what the committed result files
//! give, and an edited table is caught, named by file and table.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn check(root: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_windswarm"))
        .args(["results", "--check", "--root"])
        .arg(root)
        .output()
        .expect("run windswarm results --check")
}

/// A temporary copy of the files the generator and the check read.
fn copy_of_tree() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in windswarm::results::inputs(&root()) {
        let to = dir.path().join(&f);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(root().join(&f), &to).unwrap();
    }
    dir
}

#[test]
fn committed_tables_are_current() {
    let out = check(&root());
    assert!(
        out.status.success(),
        "the committed result tables are stale: run `cargo run --release -- results` and commit\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A README that shows no table would make the check vacuous.
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(readme.contains("<!-- results:local-estimation -->"));
}

#[test]
fn an_edited_readme_table_fails_naming_file_and_table() {
    let copy = copy_of_tree();
    assert!(
        check(copy.path()).status.success(),
        "the copy starts current"
    );
    let path = copy.path().join("README.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let open = text.find("<!-- results:local-estimation -->").unwrap();
    let row = open + text[open..].find("| low |").unwrap();
    let digit = row + text[row..].find(|c: char| c.is_ascii_digit()).unwrap();
    let mut edited = text.clone();
    let new = if &text[digit..=digit] == "9" {
        "8"
    } else {
        "9"
    };
    edited.replace_range(digit..=digit, new);
    std::fs::write(&path, edited).unwrap();
    let out = check(copy.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "an edited table passed the check");
    assert!(
        stderr.contains("README.md: table `local-estimation`"),
        "{stderr}"
    );
}

#[test]
fn a_changed_result_file_fails_until_the_tables_are_regenerated() {
    let copy = copy_of_tree();
    let metrics = copy
        .path()
        .join(windswarm::results::ESTIMATOR_REPORTS[0].metrics);
    let text = std::fs::read_to_string(&metrics).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("low,bilstm,N,"))
        .unwrap();
    let changed = text.replace(line, "low,bilstm,N,0.5,1.0");
    std::fs::write(&metrics, changed).unwrap();
    let out = check(copy.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "a changed metrics.csv passed the check"
    );
    assert!(
        stderr.contains("docs/results/local-estimation.md") && stderr.contains("0.500"),
        "{stderr}"
    );
    windswarm::results::write(copy.path()).unwrap();
    assert!(check(copy.path()).status.success());
    let readme = std::fs::read_to_string(copy.path().join("README.md")).unwrap();
    assert!(
        readme.contains("| low | 0.500 / "),
        "the README block was rewritten"
    );
}

#[test]
fn the_study_table_reads_a_committed_study() {
    // The reporting study may not be committed yet: read an earlier one in its place.
    let copy = copy_of_tree();
    let from = root().join("pinn/results/study-483acb3/summary.csv");
    let to = copy
        .path()
        .join(windswarm::results::STUDY_DIR)
        .join("summary.csv");
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::copy(from, &to).unwrap();
    let tables = windswarm::results::generate(copy.path()).unwrap();
    let head = tables.iter().find(|t| t.name == "reconstruction").unwrap();
    // paper box, profile, 4 UAS: (c) PINN mean 0.200536 / 0.192638 / 0.028582, paper 0.111 / 0.117 / 0.078.
    assert!(
        head.text
            .contains("| paper box, profile, 4 UAS (square4) | 3 | 26 s | 0.201 / 0.193 / 0.029 |")
            && head.text.contains("| 0.111 / 0.117 / 0.078 |"),
        "{}",
        head.text
    );
    let full = tables
        .iter()
        .find(|t| t.name == "reconstruction-study")
        .unwrap();
    assert!(
        full.text
            .contains("0.201 ± 0.082 / 0.193 ± 0.096 / 0.029 ± 0.013"),
        "{}",
        full.text
    );
    assert_eq!(
        full.text.matches("| paper box, profile, 4 UAS").count(),
        3,
        "(a), (b), (c)"
    );
}

#[test]
fn readmes_stay_short() {
    for readme in windswarm::results::READMES {
        let text = std::fs::read_to_string(root().join(readme)).unwrap();
        let lines = text.lines().count();
        assert!(
            lines <= 200,
            "{readme}: {lines} lines; a README is at most 200 (move reference material to docs/)"
        );
    }
}
