//! waymaker-robot plugin.
