//! Procedural rooms with exact ground truth.
