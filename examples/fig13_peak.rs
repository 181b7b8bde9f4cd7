use analog::{compile, run, PotRange, Request, Setup, SourceFile};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let patch = SourceFile::load(Path::new("patches/fig13.patch"))?;
    let mut compiled = compile(&patch)?;
    let request = Request {
        pots: vec![("Q15".into(), 0.231)],
        ..Request::default()
    };
    let setup = Setup::new(&compiled, &request, PotRange::Machine)?;
    let trace = run(&mut compiled, &setup)?.trace;
    let xdd = trace.column("xdd_g").ok_or("no channel xdd_g")?;
    let peak = xdd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    println!("peak |xdd_g| at Q15 = 0.231: {peak:.4} g");
    Ok(())
}
