//! Tracking and classification metrics against ground truth.
