// Shared helpers of the integration tests (included with `mod common;`).
#![allow(dead_code)]

use std::ffi::CString;

pub use fmi2::types::fmi2Status::{self, *};
pub use fmi2::types::*;
pub use fmi2_testlog::{Record, Recorder};

pub fn cstr(s: &str) -> CString {
    CString::new(s).unwrap()
}

/// Messages with a non-OK status.
pub fn problems(r: &[Record]) -> Vec<&Record> {
    r.iter().filter(|r| r.status != 0).collect()
}

/// Asserts that exactly one message was logged since the last take, with this status, and
/// that it contains `needle`; returns it.
pub fn expect_one(rec: &Recorder, status: fmi2Status, needle: &str) -> Record {
    let r = rec.take();
    assert_eq!(r.len(), 1, "expected exactly one message, got {r:#?}");
    assert_eq!(r[0].status, status as i32, "{r:#?}");
    assert!(
        r[0].message.contains(needle),
        "message {:?} does not contain {needle:?}",
        r[0].message
    );
    let cat = if status as i32 >= fmi2Error as i32 {
        "logStatusError"
    } else {
        "logStatusWarning"
    };
    assert_eq!(r[0].category, cat);
    r[0].clone()
}
