//! `deserialize_state` on auv_autopilot_fmu (see deserialize_state_body.rs).
#![no_main]
use auv_autopilot_fmu as fmu;
#[path = "common.rs"]
mod common;
#[path = "deserialize_state_body.rs"]
mod body;
libfuzzer_sys::fuzz_target!(|data: &[u8]| body::run(data));
