//! The instance behind an `fmi2Component`, and the saved state behind an `fmi2FMUstate`.

use std::any::TypeId;
use std::collections::BTreeSet;
use std::ffi::CString;
use std::hash::{Hash, Hasher};

use crate::logger::LogSink;
use crate::model::{FmuType, InstanceInfo, Model};
use crate::state::State;
use crate::typedata::TypeData;

pub(crate) const INSTANCE_MAGIC: u64 = 0x4649_4d32_494e_5354; // "FIM2INST"
pub(crate) const SNAPSHOT_MAGIC: u64 = 0x4649_4d32_534e_4150; // "FIM2SNAP"

/// The handle tag at offset 0 of every instance and FMU state: what it is (instance or state)
/// and of which model type. The layer reads these 16 bytes of a handle before anything else,
/// so a foreign handle (another FMU's instance or state, a stale pointer) is refused after
/// reading only its first 16 bytes, wherever the rest of the struct would lie.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tag {
    pub kind: u64,
    pub model: u64,
}

impl Tag {
    pub(crate) fn instance<M: Model>() -> Tag {
        Tag {
            kind: INSTANCE_MAGIC,
            model: model_tag::<M>(),
        }
    }

    pub(crate) fn snapshot<M: Model>() -> Tag {
        Tag {
            kind: SNAPSHOT_MAGIC,
            model: model_tag::<M>(),
        }
    }

    /// Overwrites the tag of a handle about to be freed, so that a later call with the stale
    /// handle is refused (volatile: a plain store before a deallocation may be elided).
    ///
    /// # Safety
    /// `p` must point to a live tag.
    pub(crate) unsafe fn clear(p: *mut Tag) {
        // SAFETY: `p` points to a live, aligned tag by this function's contract.
        unsafe { std::ptr::write_volatile(p, Tag { kind: 0, model: 0 }) };
    }
}

/// A 64-bit digest of `TypeId::of::<M>()`: distinct per model type (and per build), folded
/// to a constant by the compiler.
fn model_tag<M: Model>() -> u64 {
    /// FNV-1a over what `TypeId` hashes into it (whole words at a time).
    struct Digest(u64);
    impl Hasher for Digest {
        fn write(&mut self, bytes: &[u8]) {
            for b in bytes {
                self.0 ^= u64::from(*b);
                self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        // What `TypeId` hashes is one u64: one FNV-style round over the whole word (a
        // bijection, so distinct ids stay distinct) lets the compiler fold the tag to a
        // constant; the byte loop cost 41 instructions in every FMI call.
        fn write_u64(&mut self, x: u64) {
            self.0 = (self.0 ^ x).wrapping_mul(0x0000_0100_0000_01b3);
        }
        fn finish(&self) -> u64 {
            self.0
        }
    }
    let mut d = Digest(0xcbf2_9ce4_8422_2325);
    TypeId::of::<M>().hash(&mut d);
    d.finish()
}

/// The layer's own part of an instance's state (saved with the model in FMU states).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LayerState {
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub last_successful_time: f64,
    /// The first communication step size (for `canHandleVariableCommunicationStepSize=false`).
    pub first_step: Option<f64>,
}

impl LayerState {
    pub fn initial() -> LayerState {
        LayerState {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            last_successful_time: 0.0,
            first_step: None,
        }
    }
}

/// One FMU instance; `fmi2Instantiate` returns `Box::into_raw` of this.
#[repr(C)]
pub struct Instance<M: Model> {
    /// At offset 0 (`repr(C)`), checked before any other field is read.
    pub(crate) tag: Tag,
    pub(crate) sink: LogSink,
    pub(crate) info: InstanceInfo,
    pub(crate) data: &'static TypeData,
    pub(crate) ls: LayerState,
    pub(crate) model: M,
    /// Backing store of the strings returned by the last `fmi2GetString`.
    pub(crate) strings: Vec<CString>,
    /// The FMU states this instance allocated and the master has not freed (addresses of
    /// `Box<Snapshot<M>>`): a state handle is only dereferenced if it is in here, so a freed
    /// or foreign state is refused without touching its memory, and fmi2FreeInstance frees
    /// what is left.
    pub(crate) states: BTreeSet<usize>,
}

impl<M: Model> Instance<M> {
    pub(crate) fn fmu_type(&self) -> FmuType {
        self.info.fmu_type
    }
}

/// A saved FMU state; `fmi2GetFMUstate` returns `Box::into_raw` of this.
#[repr(C)]
pub(crate) struct Snapshot<M: Model> {
    /// At offset 0 (`repr(C)`).
    pub tag: Tag,
    pub ls: LayerState,
    pub fmu_type: FmuType,
    pub model: M,
}
