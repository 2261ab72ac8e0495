//! The daemon: capture thread, pipeline thread, shared state, service integration.
