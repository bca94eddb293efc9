//! waymaker-timing plugin.
