//! waymaker-planners plugin.
