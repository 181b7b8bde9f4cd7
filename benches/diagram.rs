//! Drawing time of `analog diagram` for a 1000-element patch (200 oscillators of five
//! elements, each in its own section, 200 recorder channels) and a 1000-element lag chain
//! (one group of 500 columns, folded into bands of 16). The target: under a second.
//!
//!     cargo bench --bench diagram -- --warm-up-time 1 --measurement-time 3

use analog::compiler::compile;
use analog::diagram::{self, Options};
use analog::source::SourceFile;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::fmt::Write;

fn bank(n: usize) -> String {
    let mut s = String::from("title \"bank\"\n");
    for k in 0..n {
        let (a, q) = (3 * k + 1, 2 * k + 1);
        writeln!(s, "# --- oscillator {k} ---").unwrap();
        writeln!(s, "integrator A{a} ic=80 <- Q{q}*10").unwrap();
        writeln!(s, "integrator A{} <- Q{}*10", a + 1, q + 1).unwrap();
        writeln!(s, "inverter A{} <- A{a}", a + 2).unwrap();
        writeln!(s, "pot Q{q} 0.6283 <- A{}", a + 1).unwrap();
        writeln!(s, "pot Q{} 0.6283 <- A{}", q + 1, a + 2).unwrap();
        writeln!(s, "record x{k} <- A{a} scale=0.01 unit=m").unwrap();
    }
    s
}

fn lag_chain(elements: usize) -> String {
    let mut s = String::from("pot P0 0.5 <- +REF\n");
    for i in 1..=elements / 2 {
        let prev = if i == 1 {
            "P0".to_string()
        } else {
            format!("A{}", i - 1)
        };
        writeln!(s, "integrator A{i} <- {prev}, Q{i}").unwrap();
        writeln!(s, "pot Q{i} 0.5 <- A{i}").unwrap();
    }
    s
}

fn draw(c: &mut Criterion) {
    for (name, text) in [
        ("bank_1000", bank(200)),
        ("lag_chain_1000", lag_chain(1000)),
    ] {
        let compiled = compile(&SourceFile::new("b.patch", text)).expect("compiles");
        c.bench_function(&format!("diagram_svg_{name}"), |b| {
            b.iter(|| diagram::svg(black_box(&compiled), Options::default()))
        });
    }
}

criterion_group!(benches, draw);
criterion_main!(benches);
