//! Coverage-guided fuzzing of fmi2DeSerializeFMUstate (the layer's header and checksum, then
//! each model's own decoder and validation), called in-process on the FMU crates' exports.
//!
//! Input: byte 0 picks the interface (bit 1), whether the bytes are used
//! raw (bit 2) or as edits of a real serialised state (else), and whether the checksum is
//! left as it is after the edits (bit 3; else it is recomputed), so the fuzzer gets past the checksum into the model's
//! decoder. Edits: (offset u16, xor u8) triples, then a truncation length.
//!
//! Checks: no panic/Fatal; a rejection is fmi2Error with a message and leaves the instance as
//! it was (outputs unchanged); an accepted state can be set, its outputs are never NaN, and
//! the instance then steps or fails with a message, never a panic.

use std::ffi::c_char;

use fmi2::types::*;

use super::common::*;
use super::fmu;


pub fn run(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else { return };
    let api = api();
    let me = super::fmu::model_table().capabilities.model_exchange;
    let ty = if mode & 2 == 0 || !me { fmi2CoSimulation } else { fmi2ModelExchange };
    let s = Session::new(api, ty);
    s.start(3);
    let blob = if mode & 4 != 0 {
        rest.to_vec()
    } else {
        let mut b = s.serialize_current();
        let (edits, tail) = rest.split_at(rest.len() - rest.len() % 3);
        for e in edits.chunks_exact(3) {
            let at = u16::from_le_bytes([e[0], e[1]]) as usize;
            if !b.is_empty() {
                let n = b.len();
                b[at % n] ^= e[2];
            }
        }
        if let Some(&t) = tail.first() {
            let keep = b.len().saturating_sub(t as usize % 16);
            b.truncate(keep);
        }
        // Most inputs get the checksum recomputed, so that edits reach the model's fields.
        if mode & 8 == 0 {
            fix_checksum(&mut b);
        }
        b
    };
    let mut before = vec![0.0; api.outputs.len()];
    unsafe { (api.get_real)(s.c, api.outputs.as_ptr(), before.len(), before.as_mut_ptr()) };
    s.rec.take();
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let r = unsafe { (api.deserialize)(s.c, blob.as_ptr() as *const c_char, blob.len(), &mut st) };
    s.check(r, "fmi2DeSerializeFMUstate");
    if r != fmi2Status::fmi2OK {
        assert_eq!(r, fmi2Status::fmi2Error);
        assert!(st.is_null());
        let mut now = vec![0.0; api.outputs.len()];
        unsafe { (api.get_real)(s.c, api.outputs.as_ptr(), now.len(), now.as_mut_ptr()) };
        assert_eq!(before.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                   now.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "rejected state changed the instance");
        return;
    }
    let r = unsafe { (api.set_state)(s.c, st) };
    s.check(r, "fmi2SetFMUstate");
    s.outputs_finite("after fmi2SetFMUstate of a deserialised state");
    let mut t = 0.0;
    let mut rt = 0.0;
    unsafe {
        // Whatever time the state holds: read it back (CS) and step from there.
        if ty == fmi2CoSimulation {
            if fmu::fmi2GetRealStatus(s.c, fmi2LastSuccessfulTime, &mut rt) == fmi2Status::fmi2OK {
                t = rt;
            }
            s.rec.take();
            let r = (api.do_step)(s.c, t, 0.01, 1);
            s.check(r, "fmi2DoStep after restoring");
        } else {
            let mut dx = vec![0.0; api.n_states];
            let r = (api.get_derivatives)(s.c, dx.as_mut_ptr(), dx.len());
            s.check(r, "fmi2GetDerivatives after restoring");
            if r == fmi2Status::fmi2OK {
                assert!(dx.iter().all(|v| !v.is_nan()), "NaN derivative {dx:?}");
            }
        }
        s.outputs_finite("after a step from a deserialised state");
        let r = (api.free_state)(s.c, &mut st);
        s.check(r, "fmi2FreeFMUstate");
        // And the instance recovers with a reset, whatever the state was.
        let r = (api.reset)(s.c);
        s.check(r, "fmi2Reset");
    }
    s.start(1);
    s.outputs_finite("after reset");
}
