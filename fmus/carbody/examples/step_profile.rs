//! Callgrind driver for the car body's step (instruction counts are repeatable on a loaded machine, unlike
//! time): `valgrind --tool=callgrind target/release/examples/step_profile FILE STEPS`; the instructions per
//! step are the difference of two runs with different STEPS divided by the step difference. The inputs are
//! the bench's: the start forces plus 10 kN sines on every port.
use carbody::dynamics::{Body, Settings, System};
use carbody::ModalFile;
use std::hint::black_box;
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).ok_or("usage: step_profile MODAL_FILE STEPS")?;
    let steps: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(10_000);
    let file = ModalFile::read(std::path::Path::new(path))?;
    let sys = Arc::new(System::new(&file, &Settings::default())?);
    let n_in = sys.n_inputs;
    let mut body = Body::new(sys);
    let h = 2.5e-4;
    let inputs: Vec<Vec<f64>> = (0..64)
        .map(|k| (0..n_in).map(|i| 1e4 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * h + i as f64).sin()).collect())
        .collect();
    body.step(&inputs[0], h);
    for k in 0..steps {
        body.step(black_box(&inputs[(k % 64) as usize]), h);
        black_box(body.stress(0));
    }
    eprintln!("{} modes, {steps} steps, stress[0] = {:.6e}", file.n_modes(), body.stress(0));
    Ok(())
}
