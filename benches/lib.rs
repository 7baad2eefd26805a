//! Shared fixtures of the pumaga benchmarks.
