//! The library's front door as another crate uses it: the README's example is the example
//! file `cargo test` compiles against the library, and its number is the physics'.

use crate::reference;
use std::path::PathBuf;

fn read(path: &str) -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path))
        .unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_readme_example_is_the_example_file() {
    let readme = read("README.md");
    let section = readme
        .split("\n## Library\n")
        .nth(1)
        .expect("README has a ## Library section");
    let block = section
        .split("```rust\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```rust block in ## Library");
    assert_eq!(block, read("examples/fig13_peak.rs"));
}

#[test]
fn the_readme_peak_is_the_independent_physics() {
    // The number the README shows (the last, indented line: the first is the `println!`) for the example, against the thesis physics integrated
    // here (tests/it/reference), sampled on the patch's recording grid (6 s every 1 ms).
    let readme = read("README.md");
    let printed: f64 = readme
        .rsplit_once("    peak |xdd_g| at Q15 = 0.231: ")
        .and_then(|(_, s)| s.split(" g").next())
        .and_then(|s| s.parse().ok())
        .expect("the README shows the example's output");
    let times: Vec<f64> = (0..=6000).map(|i| i as f64 * 1e-3).collect();
    let model = reference::Fig13::step(reference::kc_mode2(0.231));
    let peak =
        reference::simulate_fig13(&model, &times, reference::Options::default()).peak("xdd_g");
    // The README rounds to 4 decimals.
    assert!(
        (printed - peak).abs() < 1e-4,
        "README {printed}, physics {peak}"
    );
}
