//! One module per subcommand.

pub mod bench;
pub mod bench_plan;
pub mod bench_sac;
pub mod bench_sim;
pub mod bench_topp;
pub mod bench_validity;
pub mod compare;
pub mod config;
pub mod eval;
pub mod explore;
pub mod export_policy;
pub mod inspect;
pub mod plan;
pub mod render;
pub mod scene;
pub mod train;

/// A user error found by the CLI itself (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Fails with a [`UsageError`].
pub fn usage<T>(msg: impl Into<String>) -> anyhow::Result<T> {
    Err(UsageError(msg.into()).into())
}

/// `<run name>-<seed>` from a `…/<name>/<seed>` run directory, for the
/// default names of what `inspect` and `render` write outside it.
pub fn run_label(dir: &std::path::Path) -> String {
    let parts: Vec<String> = dir
        .components()
        .rev()
        .take(2)
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    match parts.as_slice() {
        [seed, name] => format!("{name}-{seed}"),
        [one] => one.clone(),
        _ => "run".into(),
    }
}
