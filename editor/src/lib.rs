//! The scene editor: command line, headless rendering and (soon) the egui shell.
//!
//! The binary's `main` calls [`cli::main`], which parses arguments with clap and runs one
//! subcommand. `render` draws the renderer's built-in demo scene headlessly and writes a PNG.

pub mod cli;
pub mod render_cmd;
