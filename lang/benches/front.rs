//! Front-end speed: parse, check and format the paper's controller, and parse + check a
//! 1 MB file of population declarations. Run: `cargo bench -p snn-lang --bench front`.

use std::hint::black_box;

fn main() {
    divan::main();
}

fn controller() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/controller.snn");
    std::fs::read_to_string(path).unwrap_or_default()
}

fn megabyte() -> String {
    let mut s = String::new();
    let mut k = 0usize;
    while s.len() < 1_000_000 {
        s.push_str(&format!("pop p{k}[3] {{ tonic 10 Hz; }}\n"));
        k += 1;
    }
    s
}

#[divan::bench]
fn parse_controller(b: divan::Bencher) {
    let src = controller();
    b.bench(|| snn_lang::parse(black_box(&src)).map(|f| f.items.len()));
}

#[divan::bench]
fn check_controller(b: divan::Bencher) {
    let src = controller();
    let Ok(file) = snn_lang::parse(&src) else {
        return;
    };
    b.bench(|| snn_lang::check(black_box(&file)).len());
}

#[divan::bench]
fn fmt_controller(b: divan::Bencher) {
    let src = controller();
    let Ok(file) = snn_lang::parse(&src) else {
        return;
    };
    b.bench(|| snn_lang::format_file(black_box(&file), &src).len());
}

#[divan::bench(sample_count = 10)]
fn parse_and_check_1mb(b: divan::Bencher) {
    let src = megabyte();
    b.bench(|| snn_lang::parse(black_box(&src)).map(|f| snn_lang::check(&f).len()));
}
