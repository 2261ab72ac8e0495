//! MOTChallenge text formats: ground truth and tracker output.
