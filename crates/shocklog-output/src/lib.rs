//! What leaves the tool, made safe.
//!
//! - [`terminal`]: strings that came from input (file names, MCAP topics, DBC names,
//!   CSV headers), escaped before they reach a terminal, so a log cannot move the
//!   cursor, clear the screen or write the clipboard.
//!
//! A leaf crate: it depends on nothing of shocklog's, and every crate that writes or
//! prints may use it.

pub mod terminal;
