//! V4L2 capture (crate `v4l`): format negotiation, mmap streaming, reconnect.
