//! The HTTP/JSON and websocket API.
