//! Handles and FMU states as a careless master uses them (issue 15): a state freed twice, a
//! state the master never frees, a restored header with a NaN or infinite time. Memory is
//! counted by a counting global allocator, so this file holds one test (no other test thread
//! allocating at the same time).

// A test master of the FMI layer: it calls the exported C functions with raw pointers, so it
// needs unsafe code (denied in every other crate by the workspace lints).
#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicIsize, Ordering};

use common::*;
use trivial_fmu::*;

/// Live bytes allocated through the global allocator.
static LIVE: AtomicIsize = AtomicIsize::new(0);

struct Counting;

// SAFETY: every allocation and deallocation goes to `System` unchanged; only a counter is
// added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::SeqCst);
        // SAFETY: the caller's `GlobalAlloc::alloc` contract, passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        // SAFETY: `ptr` came from `alloc` above, i.e. from `System`, with this `layout`.
        unsafe { System.dealloc(ptr, layout) };
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn instantiate(rec: &Recorder) -> fmi2Component {
    let cb = rec.callbacks();
    let name = cstr("lifecycle");
    let guid = cstr(&model_description::guid(model_table()));
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &cb,
            fmi2False,
            fmi2True,
        )
    };
    assert!(!c.is_null(), "{:#?}", rec.take());
    c
}

/// Sets up and initialises `c`.
///
/// # Safety
/// `c` is a live instance from [`instantiate`].
unsafe fn initialise(c: fmi2Component) {
    // SAFETY: `c` is a live instance (this function's contract).
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
    }
}

fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The serialised state of `c` now.
///
/// # Safety
/// `c` is a live instance from [`instantiate`].
unsafe fn blob(c: fmi2Component) -> Vec<u8> {
    let mut s: fmi2FMUstate = null_mut();
    // SAFETY: `c` is live (this function's contract); `s` is a local out-parameter.
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut s) }, fmi2OK);
    let mut size = 0;
    assert_eq!(
        // SAFETY: `s` is the state just taken from `c`; `size` is a local.
        unsafe { fmi2SerializedFMUstateSize(c, s, &mut size) },
        fmi2OK
    );
    let mut buf = vec![0u8; size];
    // SAFETY: `buf` holds `size` bytes.
    let status = unsafe { fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut fmi2Byte, size) };
    assert_eq!(status, fmi2OK);
    // SAFETY: `s` is a live state of `c`, freed once here.
    assert_eq!(unsafe { fmi2FreeFMUstate(c, &mut s) }, fmi2OK);
    buf
}

/// Writes `x` at `offset` and recomputes the trailing checksum, as a hostile master would.
fn patched(blob: &[u8], offset: usize, x: f64) -> Vec<u8> {
    let mut b = blob.to_vec();
    b[offset..offset + 8].copy_from_slice(&x.to_le_bytes());
    let n = b.len() - 8;
    let sum = fnv1a(&b[..n]);
    b[n..].copy_from_slice(&sum.to_le_bytes());
    b
}

/// Offsets of the header's times: magic 8, version 4, GUID hash 8, type 1, state 1.
const TIME: usize = 22;
const START_TIME: usize = 30;
const LAST_SUCCESSFUL_TIME: usize = 38;

#[test]
fn states_freed_twice_unfreed_states_and_crafted_header_times() {
    let rec = Recorder::new();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        // 1. GetFMUstate(&s); p = s; FreeFMUstate(&s); FreeFMUstate(&p): the second free is
        //    refused (it aborted with a double free before the registry).
        let c = instantiate(&rec);
        initialise(c);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
        let mut p = s;
        assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2OK);
        assert!(s.is_null());
        assert_eq!(fmi2FreeFMUstate(c, &mut p), fmi2Error);
        expect_one(&rec, fmi2Error, "already freed");
        assert_eq!(fmi2SetFMUstate(c, p), fmi2Error);
        expect_one(&rec, fmi2Error, "already freed");
        // A state is only valid for the instance that made it.
        let other = instantiate(&rec);
        let mut t: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(other, &mut t), fmi2OK);
        assert_eq!(fmi2SetFMUstate(c, t), fmi2Error);
        expect_one(&rec, fmi2Error, "not a state of this instance");
        assert_eq!(fmi2FreeFMUstate(c, &mut t), fmi2Error);
        rec.take();
        fmi2FreeInstance(other);

        // 2. A restored header with a NaN or infinite time is refused with a message.
        let u = 1.0f64;
        assert_eq!(fmi2SetReal(c, &VR_U, 1, &u), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, fmi2True), fmi2OK);
        let good = blob(c);
        for (offset, what) in [
            (TIME, "time"),
            (START_TIME, "startTime"),
            (LAST_SUCCESSFUL_TIME, "lastSuccessfulTime"),
        ] {
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let bad = patched(&good, offset, x);
                let mut out: fmi2FMUstate = null_mut();
                assert_eq!(
                    fmi2DeSerializeFMUstate(c, bad.as_ptr() as _, bad.len(), &mut out),
                    fmi2Error,
                    "{what} = {x}"
                );
                expect_one(&rec, fmi2Error, what);
                assert!(out.is_null());
            }
        }
        // Times out of order (the time before the start) are refused too.
        let bad = patched(&good, TIME, -1.0);
        let mut out: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bad.as_ptr() as _, bad.len(), &mut out),
            fmi2Error
        );
        expect_one(&rec, fmi2Error, "out of order");
        // The checks do not refuse the genuine bytes, and the instance went on unchanged.
        let mut x = f64::NAN;
        assert_eq!(fmi2GetReal(c, &VR_Y, 1, &mut x), fmi2OK);
        assert_eq!(
            fmi2DeSerializeFMUstate(c, good.as_ptr() as _, good.len(), &mut out),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(c, out), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, fmi2True), fmi2OK);
        assert!(problems(&rec.take()).is_empty());
        fmi2FreeInstance(c);

        // 3. fmi2FreeInstance frees the states the master did not free: a cycle of
        //    instantiate, take 3 states, free the instance leaves no byte behind.
        let cycle = |rec: &Recorder| {
            let c = instantiate(rec);
            initialise(c);
            for _ in 0..3 {
                let mut s: fmi2FMUstate = null_mut();
                assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
            }
            let b = blob(c);
            let mut s: fmi2FMUstate = null_mut();
            assert_eq!(
                fmi2DeSerializeFMUstate(c, b.as_ptr() as _, b.len(), &mut s),
                fmi2OK
            );
            fmi2FreeInstance(c);
        };
        cycle(&rec); // first use builds the per-type cache
        rec.take();
        // Three batches: a leak per cycle shows in every batch, while an allocation the test
        // harness makes on its own thread now and then (seen: 900 bytes in 1 run of 15) shows
        // in one at most.
        let leaks: Vec<isize> = (0..3)
            .map(|_| {
                let before = LIVE.load(Ordering::SeqCst);
                for _ in 0..100 {
                    cycle(&rec);
                }
                rec.take();
                LIVE.load(Ordering::SeqCst) - before
            })
            .collect();
        assert_eq!(
            leaks.iter().min(),
            Some(&0),
            "bytes left behind by each batch of 100 cycles: {leaks:?}"
        );
    }
}
