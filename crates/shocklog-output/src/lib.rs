//! What leaves the tool, made safe.
//!
//! - [`terminal`]: strings that came from input (file names, MCAP topics, DBC names,
//!   CSV headers), escaped before they reach a terminal, so a log cannot move the
//!   cursor, clear the screen or write the clipboard.
//! - [`files`]: files written whole (a temporary file renamed into place), never
//!   through a symlink, never over an input, and session folders with safe names
//!   swapped into `--out` as one.
//!
//! A leaf crate: it depends on nothing of shocklog's, and every crate that writes or
//! prints may use it.

pub mod files;
pub mod terminal;
