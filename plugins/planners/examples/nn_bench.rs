//! Nearest-neighbour timing: the linear scan of `FlatStates` against the
//! `KdIndex` (k-d tree plus a scanned tail), inserting one state and
//! querying once per step as the planners do, on uniform states in
//! `[-3, 3]^dof`. Prints one JSON object per (dof, n, k).
//!
//! `cargo run --release -p waymaker-planners --example nn_bench`

use std::time::Instant;

use rand::{Rng, SeedableRng};
use waymaker::SeededRng;
use waymaker_planners::nn::{FlatStates, KdIndex};

fn main() {
    for dof in [4usize, 7] {
        for n in [500usize, 2000, 10000] {
            for k in [1usize, 10] {
                let mut rng = SeededRng::seed_from_u64(1);
                let points: Vec<Vec<f64>> = (0..2 * n)
                    .map(|_| (0..dof).map(|_| rng.random_range(-3.0..3.0)).collect())
                    .collect();
                let mut out = Vec::new();
                let mut checksum = 0u64;
                // Linear scan: grow to n, then n insert+query steps.
                let mut s = FlatStates::new(dof);
                for p in &points[..n] {
                    s.push(p);
                }
                let t = Instant::now();
                for p in &points[n..] {
                    s.k_nearest(p, k, usize::MAX, &mut out);
                    checksum += out[0].1 as u64;
                    s.push(p);
                }
                let linear_ns = t.elapsed().as_nanos() as f64 / n as f64;
                let mut s = FlatStates::new(dof);
                let mut index = KdIndex::default();
                for p in &points[..n] {
                    s.push(p);
                }
                index.sync(&s);
                let t = Instant::now();
                for p in &points[n..] {
                    index.sync(&s);
                    index.k_nearest(&s, p, k, usize::MAX, |_| true, &mut out);
                    checksum -= out[0].1 as u64;
                    s.push(p);
                }
                let kd_ns = t.elapsed().as_nanos() as f64 / n as f64;
                assert_eq!(checksum, 0, "k-d index and scan disagree");
                println!(
                    "{{\"dof\":{dof},\"n\":{n},\"k\":{k},\"linear_ns_per_query\":{linear_ns:.0},\"kd_ns_per_query\":{kd_ns:.0},\"speedup\":{:.2}}}",
                    linear_ns / kd_ns
                );
            }
        }
    }
}
