//! The folded hand-written RK4 of fig13 (the baseline of `benches/fig13.rs`) for 10⁶ steps at
//! k_c = 23.1, dt = 1e-4: the same work as `analog run patches/fig13.patch --pot Q15=0.231
//! --time 100 --dt 1e-4 --quiet` without the lamps, the recorder or the setup. For instruction
//! counts that hold under load:
//!
//!     cargo build --release --example fig13_hand_folded
//!     valgrind --tool=callgrind target/release/examples/fig13_hand_folded

#[allow(dead_code)]
#[path = "../benches/hand/fig13.rs"]
mod hand;

fn main() {
    let steps = std::hint::black_box(1_000_000);
    let s = hand::hand_folded(
        std::hint::black_box(23.1),
        std::hint::black_box(1e-4),
        steps,
    );
    println!("{s:?}");
}
