//! `drklc check` reports checked-in descriptions that no longer match the rules (E0903, as
//! `cargo fmt --check` does for formatting), and `drklc build` refreshes them.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

fn drklc(args: &[&str], dir: &Path) -> (i32, String) {
    let out = Command::cargo_bin("drklc")
        .unwrap()
        .args(args)
        .arg(dir)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap(), text)
}

#[test]
fn edited_description_template_makes_descriptions_stale_until_build() {
    let starter = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
    let tmp = tempfile::tempdir().unwrap();
    let project = tmp.path().join("starter");
    copy_dir(&starter, &project);
    assert_eq!(
        drklc(&["check"], &project).0,
        0,
        "the starter's descriptions are current"
    );

    let rules = project.join("rules/risks.drkl");
    let text = std::fs::read_to_string(&rules).unwrap();
    let edited = text.replacen("brakes hard;", "brakes sharply;", 1);
    assert_ne!(text, edited, "the template to edit exists");
    std::fs::write(&rules, edited).unwrap();

    let (code, out) = drklc(&["check"], &project);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("E0903") && out.contains("rules.json") && out.contains("drklc build"),
        "{out}"
    );

    let build_out = tmp.path().join("out");
    let status = Command::cargo_bin("drklc")
        .unwrap()
        .arg("build")
        .arg(&project)
        .arg("--out")
        .arg(&build_out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert_eq!(
        drklc(&["check"], &project).0,
        0,
        "build refreshed the descriptions"
    );
}

/// A checkout with CRLF line endings everywhere (git's `autocrlf` on Windows) checks clean:
/// its descriptions say what the rules generate, whatever their line endings (before, both
/// files were E0903 on every such checkout). A real difference is still one.
#[test]
fn a_crlf_checkout_is_current() {
    let starter = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
    let tmp = tempfile::tempdir().unwrap();
    let project = tmp.path().join("starter");
    copy_dir(&starter, &project);
    let mut crlf = Vec::new();
    for dir in ["rules", "ontology", "descriptions"] {
        for entry in std::fs::read_dir(project.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            std::fs::write(&path, text.replace('\n', "\r\n")).unwrap();
            crlf.push(path);
        }
    }
    assert!(crlf.iter().any(|p| p.ends_with("descriptions/rules.md")));
    let (code, out) = drklc(&["check"], &project);
    assert_eq!(code, 0, "{out}");
    let (code, out) = drklc(&["fmt", "--check"], &project);
    assert_eq!(code, 0, "{out}");

    let md = project.join("descriptions/rules.md");
    let text = std::fs::read_to_string(&md).unwrap();
    std::fs::write(&md, text.replacen("brakes hard", "brakes sharply", 1)).unwrap();
    let (code, out) = drklc(&["check"], &project);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("E0903") && out.contains("rules.md"), "{out}");
}
