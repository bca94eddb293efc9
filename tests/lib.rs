//! Cross-crate tests of waymaker live in `pipeline.rs`; this crate has no
//! library code of its own.
