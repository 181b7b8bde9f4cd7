//! Golden traces: every run in tests/golden/runs.txt against its committed CSV, through the
//! real binary and `--expect`. This test never writes a golden file; `scripts/bless-golden.sh`
//! does, on request.

use std::process::Command;

/// Same binary, same inputs: only floating-point differences of another libm may remain.
const TOL: &str = "1e-6";

#[test]
fn runs_match_their_golden_traces() {
    let root = env!("CARGO_MANIFEST_DIR");
    let list = std::fs::read_to_string(format!("{root}/tests/golden/runs.txt")).unwrap();
    let mut failures = Vec::new();
    let mut count = 0;
    for line in list
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
    {
        let mut words = line.split_whitespace();
        let (name, patch) = (words.next().unwrap(), words.next().unwrap());
        let golden = format!("tests/golden/{name}.csv");
        assert!(
            std::path::Path::new(root).join(&golden).exists(),
            "{golden} is missing: run scripts/bless-golden.sh and commit it"
        );
        let out = Command::new(env!("CARGO_BIN_EXE_analog"))
            .current_dir(root)
            .args(["run", patch])
            .args(words)
            .args(["--quiet", "--expect", &golden, "--tol", TOL])
            .output()
            .unwrap();
        count += 1;
        if !out.status.success() {
            failures.push(format!(
                "{name}: exit {:?}\n{}{}",
                out.status.code(),
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    assert!(count >= 9, "runs.txt lists {count} runs");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
