//! `value_refs` on trivial_fmu (see value_refs_body.rs).
#![no_main]
use trivial_fmu as fmu;
#[path = "common.rs"]
mod common;
#[path = "value_refs_body.rs"]
mod body;
libfuzzer_sys::fuzz_target!(|data: &[u8]| body::run(data));
