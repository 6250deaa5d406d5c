//! Library part of the `flexjoint` command (shared with its fuzz targets).

pub mod args;
pub mod numbers;
