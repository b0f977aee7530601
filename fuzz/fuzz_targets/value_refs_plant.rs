//! `value_refs` on auv_plant_fmu (see value_refs_body.rs).
#![no_main]
use auv_plant_fmu as fmu;
#[path = "common.rs"]
mod common;
#[path = "value_refs_body.rs"]
mod body;
libfuzzer_sys::fuzz_target!(|data: &[u8]| body::run(data));
