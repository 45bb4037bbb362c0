//! The LLM front end: an OpenAI-compatible chat client ([`client`]), a loopback server that
//! replays recorded or scripted answers ([`server`]), and the staged translation of a task in
//! natural language into a checked PDDL goal and constraint spec ([`translate`]).

pub mod client;
pub mod server;
pub mod translate;
