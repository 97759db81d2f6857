//! Whole-system tests. One binary, one module per concern.

mod closed_loop;
mod layering;
mod uq;
mod wind;
