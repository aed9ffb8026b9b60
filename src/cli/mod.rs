//! The command line's longer commands, one file each; `main.rs` parses the
//! arguments and dispatches.

pub mod bench;
pub mod sweep;
