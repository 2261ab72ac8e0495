//! The synthetic camera: a deterministic renderer of grey surveillance scenes with exact
//! ground truth.
