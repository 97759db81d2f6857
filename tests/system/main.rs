//! Whole-system tests. One binary, one module per concern.

mod closed_loop;
mod faults;
mod layering;
mod requirements;
mod sensing;
mod tune;
mod uq;
mod wind;
