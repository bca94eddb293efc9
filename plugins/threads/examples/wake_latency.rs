//! What a hand-over costs when the helper has gone to sleep: the caller
//! works alone for a pause, then joins an empty job, with the default spin
//! and with a spin longer than every pause. One JSON object per pause and
//! spin: the mean time of the join after the pause and how often the
//! helper slept.
//!
//! ```sh
//! cargo run --release -p waymaker-threads --example wake_latency
//! ```

use std::time::{Duration, Instant};

use waymaker_threads::{HelperThreads, DEFAULT_SPIN};

fn main() -> std::io::Result<()> {
    let joins = 300;
    for spin in [DEFAULT_SPIN, Duration::from_millis(5)] {
        let threads = HelperThreads::with_spin(1, "wake-latency", spin, || {})?;
        for pause_us in [50u64, 150, 250, 500, 1000, 3000] {
            let pause = Duration::from_micros(pause_us);
            threads.join(|| (), || ());
            let sleeps_before = threads.helper_sleeps();
            let mut total = Duration::ZERO;
            for _ in 0..joins {
                let start = Instant::now();
                while start.elapsed() < pause {
                    std::hint::spin_loop();
                }
                let start = Instant::now();
                threads.join(|| (), || ());
                total += start.elapsed();
            }
            println!(
                "{{\"spin_us\":{},\"pause_us\":{pause_us},\"join_us\":{:.2},\"helper_sleeps\":{},\"joins\":{joins}}}",
                spin.as_micros(),
                total.as_secs_f64() * 1e6 / joins as f64,
                threads.helper_sleeps() - sleeps_before,
            );
        }
    }
    Ok(())
}
