//! Shared helpers for the wind tests: the benchmark's seeded fields and an independent direct
//! transcription to compare `global` against.
#![allow(dead_code)]

pub mod direct;
pub mod fields;
