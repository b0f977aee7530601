//! Coverage-guided fuzzing of the value-reference dispatch: get/set of every base type with
//! any value reference and value, in any of the states Instantiated, InitializationMode and
//! StepComplete/ContinuousTimeMode, interleaved with steps; in-process on the FMU crates.
//!
//! Input: byte 0 picks the interface (bit 1); then 14-byte operations:
//! [op u8][state u8][vr u32][value 8 bytes].
//!
//! Checks: no panic/Fatal; every non-OK status has a message; fmi2GetReal with fmi2OK never
//! returns NaN; after an fmi2Error, fmi2Reset and a short session work with finite outputs.

use std::ffi::CString;

use fmi2::types::*;

use super::common::*;



pub fn run(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else { return };
    let api = api();
    let ty = if mode & 2 == 0 { fmi2CoSimulation } else { fmi2ModelExchange };
    let s = Session::new(api, ty);
    let mut phase = 0u8; // 0 Instantiated, 1 InitializationMode, 2 running
    let mut t = 0.0f64;
    for op in rest.chunks_exact(14).take(64) {
        let kind = op[0] % 10;
        let want_phase = op[1] % 3;
        let raw = u32::from_le_bytes([op[2], op[3], op[4], op[5]]);
        // Mostly value references near the used range, sometimes anything.
        let vr = if raw & 0x8000_0000 != 0 { raw } else { raw % (api.max_vr + 8) };
        let bytes: [u8; 8] = op[6..14].try_into().unwrap();
        let x = f64::from_le_bytes(bytes);
        let i = i32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
        unsafe {
            while phase < want_phase {
                let r = match phase {
                    0 => {
                        let r = (api.setup)(s.c, 0, 0.0, 0.0, 0, 0.0);
                        s.check(r, "setup");
                        (api.enter_init)(s.c)
                    }
                    _ => {
                        let r = (api.exit_init)(s.c);
                        if r as i32 <= 1 && ty == fmi2ModelExchange {
                            s.rec.take();
                            (api.enter_ct)(s.c)
                        } else {
                            r
                        }
                    }
                };
                s.check(r, "advance phase");
                if r as i32 > 1 {
                    recover(&s, &mut phase, &mut t);
                    break;
                }
                phase += 1;
            }
            let vrs = [vr];
            let r = match kind {
                0 => {
                    let mut v = [0.0];
                    let r = (api.get_real)(s.c, vrs.as_ptr(), 1, v.as_mut_ptr());
                    if r == fmi2Status::fmi2OK {
                        assert!(!v[0].is_nan(), "fmi2GetReal(vr {vr}) = NaN with fmi2OK");
                    }
                    r
                }
                1 | 2 => (api.set_real)(s.c, vrs.as_ptr(), 1, [x].as_ptr()),
                3 => (api.get_integer)(s.c, vrs.as_ptr(), 1, [0].as_mut_ptr()),
                4 => (api.set_integer)(s.c, vrs.as_ptr(), 1, [i].as_ptr()),
                5 => (api.get_boolean)(s.c, vrs.as_ptr(), 1, [0].as_mut_ptr()),
                6 => (api.set_boolean)(s.c, vrs.as_ptr(), 1, [i].as_ptr()),
                7 => {
                    let mut p: [fmi2String; 1] = [std::ptr::null()];
                    (api.get_string)(s.c, vrs.as_ptr(), 1, p.as_mut_ptr())
                }
                8 => {
                    let text = CString::new(bytes.iter().map(|b| b.max(&1)).copied().collect::<Vec<u8>>()).unwrap();
                    (api.set_string)(s.c, vrs.as_ptr(), 1, [text.as_ptr()].as_ptr())
                }
                _ if phase == 2 && ty == fmi2CoSimulation => {
                    // A step of 1 ms .. 0.26 s.
                    let h = 0.001 * (1 + (op[6] as u32)) as f64;
                    let r = (api.do_step)(s.c, t, h, 1);
                    if r as i32 <= 1 {
                        t += h;
                    }
                    r
                }
                _ => fmi2Status::fmi2OK,
            };
            s.check(r, "dispatch call");
            if r == fmi2Status::fmi2Error {
                recover(&s, &mut phase, &mut t);
            }
        }
    }
}

/// After an fmi2Error: reset, then a short session must work with finite outputs.
unsafe fn recover(s: &Session, phase: &mut u8, t: &mut f64) {
    let r = (s.api.reset)(s.c);
    s.check(r, "fmi2Reset after an error");
    assert_eq!(r, fmi2Status::fmi2OK);
    s.start(2);
    s.outputs_finite("after error + reset");
    *phase = 2;
    *t = if s.fmu_type == fmi2CoSimulation { 0.02 } else { 0.0 };
}
