//! `vigil eval` as a user meets it: the table, and clear errors on bad input.

use std::path::Path;
use std::process::{Command, Output};

fn vigil_eval(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vigil"))
        .arg("eval")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

const GT: &str = "1,1,10,10,20,40,1,1,1\n2,1,12,10,20,40,1,1,1\n1,2,100,10,40,20,1,3,1\n";
const PRED: &str = "1,5,10,10,20,40,1,1,-1,-1\n2,5,12,11,20,40,1,1,-1,-1\n";

#[test]
fn prints_a_table() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gt.txt", GT);
    write(dir.path(), "pred.txt", PRED);
    let out = vigil_eval(&["--gt", "gt.txt", "--pred", "pred.txt"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    // 3 GT boxes, 2 paired, 1 missed: MOTA 1 - 1/3.
    assert!(text.contains("MOTA                       66.7 %"), "{text}");
    assert!(text.contains("false negatives            1"), "{text}");
    assert!(
        text.contains("person accuracy            100.0 %"),
        "{text}"
    );
    assert!(text.contains("vehicle accuracy           -"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.split_whitespace().eq(["vehicle", "0", "0", "1"])),
        "the car's track is unmatched:\n{text}"
    );
}

#[test]
fn several_sequences_print_each_and_the_combined_counts() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gt.txt", GT);
    write(dir.path(), "pred.txt", PRED);
    let args = [
        "--gt", "gt.txt", "--pred", "pred.txt", "--gt", "gt.txt", "--pred", "pred.txt",
    ];
    let out = vigil_eval(&[&args[..], &["--json"]].concat(), dir.path());
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["sequences"].as_array().unwrap().len(), 2);
    assert_eq!(v["combined"]["gt"], 6);
    assert_eq!(v["combined"]["fn"], 2);
    let out = vigil_eval(&args, dir.path());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("Combined (2 sequences, counts summed)"),
        "{text}"
    );
}

fn error_of(args: &[&str], dir: &Path) -> String {
    let out = vigil_eval(args, dir);
    assert!(!out.status.success(), "vigil eval {args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn malformed_lines_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gt.txt", GT);
    write(
        dir.path(),
        "bad.txt",
        "1,5,10,10,20,40,1,1,-1,-1\n\n2,5,12,eleven,20,40\n",
    );
    let err = error_of(&["--gt", "gt.txt", "--pred", "bad.txt"], dir.path());
    assert!(
        err.contains("bad.txt:3: field 4 (top) is not a number: \"eleven\""),
        "{err}"
    );

    write(dir.path(), "short.txt", "1,1,10,10\n");
    let err = error_of(&["--gt", "short.txt", "--pred", "gt.txt"], dir.path());
    assert!(err.contains("short.txt:1: expected at least 6"), "{err}");

    write(
        dir.path(),
        "dup.txt",
        "1,1,0,0,5,5\n2,1,0,0,5,5\n1,1,3,3,5,5\n",
    );
    let err = error_of(&["--gt", "dup.txt", "--pred", "gt.txt"], dir.path());
    assert!(
        err.contains("dup.txt:3: id 1 appears twice in frame 1 (first on line 1)"),
        "{err}"
    );

    write(dir.path(), "nan.txt", "1,1,nan,0,5,5\n");
    let err = error_of(&["--gt", "gt.txt", "--pred", "nan.txt"], dir.path());
    assert!(
        err.contains("nan.txt:1: field 3 (left) is not a finite number"),
        "{err}"
    );
}

#[test]
fn other_mistakes_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gt.txt", GT);
    let err = error_of(&["--gt", "gt.txt", "--pred", "missing.txt"], dir.path());
    assert!(err.contains("cannot read missing.txt"), "{err}");
    let err = error_of(
        &["--gt", "gt.txt", "--gt", "gt.txt", "--pred", "gt.txt"],
        dir.path(),
    );
    assert!(err.contains("give one --pred per --gt"), "{err}");
    let err = error_of(
        &["--gt", "gt.txt", "--pred", "gt.txt", "--iou", "1.5"],
        dir.path(),
    );
    assert!(err.contains("IoU threshold 1.5 is not in (0, 1]"), "{err}");
}
