//! waymaker-rapier plugin.
