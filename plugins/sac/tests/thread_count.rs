//! The automatic thread count: `num_threads`, else `OMP_NUM_THREADS`, else
//! the cores. One test in its own binary, because it changes the process's
//! environment.

use waymaker::Error;
use waymaker_sac::SacConfig;

#[test]
fn num_threads_then_omp_num_threads_then_the_cores() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let auto = SacConfig::default();
    let fixed = SacConfig {
        num_threads: Some(3),
        ..SacConfig::default()
    };

    std::env::remove_var("OMP_NUM_THREADS");
    assert_eq!(auto.threads(), cores.min(4));
    assert!(auto.validate().is_ok());

    std::env::set_var("OMP_NUM_THREADS", "1");
    assert_eq!(auto.threads(), 1);
    assert_eq!(fixed.threads(), 3, "the config's own value wins");

    std::env::set_var("OMP_NUM_THREADS", "two");
    match auto.validate() {
        Err(Error::Config { field, message, .. }) => {
            assert_eq!(field, "agent.num_threads");
            assert!(
                message.contains("OMP_NUM_THREADS") && message.contains("\"two\""),
                "{message}"
            );
        }
        other => panic!("expected a config error, got {other:?}"),
    }
    assert!(fixed.validate().is_ok(), "ignored when num_threads is set");
    std::env::remove_var("OMP_NUM_THREADS");
}
