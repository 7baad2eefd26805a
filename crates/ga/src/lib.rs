//! pumaga-ga: the island-model genetic algorithm engine and the planners built on it.

pub mod engine;
