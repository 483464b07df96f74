//! Shared fixtures for poe benchmarks.
