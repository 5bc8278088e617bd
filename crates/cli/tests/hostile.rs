//! The hostile-input suite: every case of `tests/hostile/suite.toml` run
//! through the `impedance` binary from the repository root (the table's
//! header documents its fields).
//!
//! Each case must end with its exit code and its message fragments, never a
//! panic; an error message appears exactly when the exit code is not 0; a
//! successful run writes no non-finite number (JSON has none: serde writes
//! NaN and infinity as `null`, so `null` may appear only where the output
//! format defines it as "undefined"). Every file in `tests/hostile/` must be
//! used by some case.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde::Deserialize;
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Suite {
    case: Vec<Case>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    what: String,
    args: Vec<String>,
    #[serde(default)]
    stdout: Sink,
    exit: i32,
    stderr: Vec<String>,
    outcome: Outcome,
    /// Fragments stdout must contain (a flag in the output).
    #[serde(default)]
    stdout_contains: Vec<String>,
    /// Files of `tests/hostile/` the case reads without naming them in
    /// `args` (a robot file named by a scenario).
    #[serde(default)]
    uses: Vec<String>,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum Sink {
    /// Captured and checked.
    #[default]
    Captured,
    /// A pipe whose read end is closed before the program starts.
    Closed,
    /// `/dev/full`: every write fails with "no space left".
    Full,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Debug)]
#[serde(rename_all = "lowercase")]
enum Outcome {
    Error,
    Flag,
    Success,
}

/// Inputs too large to keep in the repository, written by the runner:
/// `nested-N` is `tests/hostile/urdf/arm.urdf` with a `<gazebo>` block
/// holding `N` nested `<plugin>` elements (levels 3 to `N + 2`).
fn generate(name: &str, dir: &Path) -> PathBuf {
    let n: usize = name
        .strip_prefix("nested-")
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("unknown generated input `{name}`"));
    let arm = std::fs::read_to_string(root().join("tests/hostile/urdf/arm.urdf")).expect("arm");
    let block = format!(
        "<gazebo>\n{}{}</gazebo>\n</robot>",
        "<plugin>\n".repeat(n),
        "</plugin>".repeat(n)
    );
    let path = dir.join(format!("{name}.urdf"));
    std::fs::write(&path, arm.replace("</robot>", &block)).expect("write");
    path
}

/// `null` is "undefined" in these fields of `inspect` (singular `M` or
/// `J M⁻¹ Jᵀ`) and nowhere else.
const MAY_BE_NULL: [&str; 4] = ["qdd_aba", "Lambda", "cond_Lambda", "N3"];

/// `null` in the summary of a run that completed means "absent" in these
/// fields (no error, no fallback cycle, nothing non-finite) and nowhere else.
const SUMMARY_MAY_BE_NULL: [&str; 4] = [
    ".error",
    ".first_fallback_t",
    ".non_finite.first_t",
    ".non_finite.first",
];

/// Every `null` in `v`, as a path.
fn nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_string()),
        Value::Array(xs) => xs
            .iter()
            .enumerate()
            .for_each(|(i, x)| nulls(x, &format!("{path}[{i}]"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| nulls(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

/// What is wrong with the stdout of a successful run.
fn check_stdout(args: &[String], stdout: &str) -> Result<(), String> {
    if args.first().map(String::as_str) == Some("simulate") {
        let v: Value =
            serde_json::from_str(stdout).map_err(|e| format!("stdout is not JSON: {e}"))?;
        let mut found = Vec::new();
        nulls(&v, "", &mut found);
        let unexpected: Vec<&String> = found
            .iter()
            .filter(|p| !SUMMARY_MAY_BE_NULL.contains(&p.as_str()))
            .collect();
        if unexpected.is_empty() {
            return Ok(());
        }
        return Err(format!("summary: null at {unexpected:?}"));
    }
    if args.first().map(String::as_str) != Some("inspect") {
        let bad = ["NaN", "inf", "null"];
        return match bad.iter().find(|b| stdout.contains(*b)) {
            Some(b) => Err(format!("stdout contains `{b}`")),
            None => Ok(()),
        };
    }
    let v: Value = serde_json::from_str(stdout).map_err(|e| format!("stdout is not JSON: {e}"))?;
    let cases = v["cases"].as_array().ok_or("no `cases` in the output")?;
    for c in cases {
        // The input id is echoed as given: only the results are checked.
        let mut found = Vec::new();
        nulls(&c["results"], "results", &mut found);
        let unexpected: Vec<&String> = found
            .iter()
            .filter(|p| !MAY_BE_NULL.iter().any(|f| **p == format!("results.{f}")))
            .collect();
        if !unexpected.is_empty() {
            return Err(format!("case {}: null at {unexpected:?}", c["id"]));
        }
    }
    Ok(())
}

/// Runs one case; the list of what went wrong.
fn run(case: &Case, tmp: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let args: Vec<String> = case
        .args
        .iter()
        .map(
            |a| match a.strip_prefix("{gen:").and_then(|g| g.strip_suffix('}')) {
                Some(name) => generate(name, tmp).display().to_string(),
                None => a.replace("{tmp}", &tmp.display().to_string()),
            },
        )
        .collect();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_impedance"));
    cmd.args(&args).current_dir(root()).stdin(Stdio::null());
    match case.stdout {
        Sink::Captured => {
            cmd.stdout(Stdio::piped());
        }
        Sink::Closed => {
            let (reader, writer) = std::io::pipe().expect("pipe");
            drop(reader);
            cmd.stdout(writer);
        }
        Sink::Full => {
            let full = std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .expect("/dev/full");
            cmd.stdout(full);
        }
    }
    let out = cmd
        .stderr(Stdio::piped())
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let code = out.status.code();
    if code != Some(case.exit) {
        problems.push(format!("exit {code:?}, expected {}", case.exit));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("panicked".into());
    }
    match (code == Some(0), stderr.is_empty()) {
        (true, false) => problems.push("exit 0 with a message on stderr".into()),
        (false, true) => problems.push("an error exit without a message".into()),
        (false, false) if !stderr.starts_with("error: ") => {
            problems.push("the message does not start with `error: `".into());
        }
        _ => {}
    }
    for f in &case.stderr {
        if !stderr.contains(f.as_str()) {
            problems.push(format!("stderr lacks `{f}`"));
        }
    }
    for f in &case.stdout_contains {
        if !stdout.contains(f.as_str()) {
            problems.push(format!("stdout lacks `{f}`"));
        }
    }
    if (case.outcome == Outcome::Error) != (case.exit != 0) {
        problems.push(format!(
            "outcome {:?} with exit {}",
            case.outcome, case.exit
        ));
    }
    if code == Some(0) && case.stdout == Sink::Captured {
        if let Err(e) = check_stdout(&args, &stdout) {
            problems.push(e);
        }
    }
    if !problems.is_empty() {
        problems.push(format!(
            "stderr: {}",
            stderr.chars().take(400).collect::<String>()
        ));
    }
    problems
}

fn load_suite() -> Suite {
    let path = root().join("tests/hostile/suite.toml");
    toml::from_str(&std::fs::read_to_string(&path).expect("suite.toml")).expect("suite.toml parses")
}

#[test]
fn every_hostile_input_ends_as_the_table_says() {
    let suite = load_suite();
    let tmp = std::env::temp_dir().join(format!("impedance-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("tmp");
    let mut failures = Vec::new();
    let mut counts = [0usize; 3];
    for case in &suite.case {
        counts[case.outcome as usize] += 1;
        let problems = run(case, &tmp);
        if !problems.is_empty() {
            failures.push(format!(
                "{} ({}):\n    {}",
                case.name,
                case.what,
                problems.join("\n    ")
            ));
        }
    }
    std::fs::remove_dir_all(&tmp).ok();
    eprintln!(
        "{} hostile inputs: {} clean errors, {} flags, {} successes",
        suite.case.len(),
        counts[Outcome::Error as usize],
        counts[Outcome::Flag as usize],
        counts[Outcome::Success as usize]
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        suite.case.len(),
        failures.join("\n")
    );
}

#[test]
fn the_table_is_consistent_and_uses_every_file() {
    let suite = load_suite();
    let mut names = BTreeSet::new();
    for c in &suite.case {
        assert!(names.insert(&c.name), "name `{}` is used twice", c.name);
        assert!(!c.what.is_empty(), "{}: no `what`", c.name);
    }
    let dir = root().join("tests/hostile");
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let rel = path
                .strip_prefix(root())
                .expect("inside")
                .to_string_lossy()
                .replace('\\', "/");
            let rel = rel.trim_start_matches("./").to_string();
            if rel.ends_with("suite.toml") {
                continue;
            }
            let used = suite
                .case
                .iter()
                .any(|c| c.args.iter().chain(&c.uses).any(|a| *a == rel));
            assert!(used, "{rel} is in no case of the suite");
        }
    }
}
