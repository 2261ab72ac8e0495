//! The daemon's typed configuration (`config/vigil.toml`).
