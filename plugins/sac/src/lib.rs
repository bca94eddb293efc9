//! waymaker-sac plugin.
