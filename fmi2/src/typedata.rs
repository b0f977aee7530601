//! What the layer precomputes once per model type: GUID, value-reference index, per-variable
//! settability masks.

use std::ptr::null_mut;
use std::sync::atomic::{AtomicPtr, Ordering};

use model_description::{Causality, Initial, Kind, ModelTable, Variability, Variable};

use crate::model::{ever_settable, ModelError, Var};
use crate::state::mask;

/// The four value-reference spaces of FMI 2.0 (Enumeration shares Integer's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Base {
    Real = 0,
    Integer = 1,
    Boolean = 2,
    String = 3,
}

impl Base {
    pub fn of(v: &Variable) -> Base {
        match v.kind {
            Kind::Real { .. } => Base::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => Base::Integer,
            Kind::Boolean => Base::Boolean,
            Kind::String => Base::String,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Base::Real => "Real",
            Base::Integer => "Integer",
            Base::Boolean => "Boolean",
            Base::String => "String",
        }
    }
}

/// vr -> index for one base type: dense vector when the value references are compact,
/// otherwise a sorted vector with binary search.
#[derive(Debug, Clone)]
enum VrMap {
    Dense(Vec<u32>),
    Sorted(Vec<(u32, u32)>),
}

const NONE: u32 = u32::MAX;

impl VrMap {
    fn build(mut pairs: Vec<(u32, u32)>) -> VrMap {
        pairs.sort_unstable();
        let max = pairs.last().map_or(0, |p| p.0 as usize);
        if max <= 4 * pairs.len() + 256 {
            let mut d = vec![NONE; if pairs.is_empty() { 0 } else { max + 1 }];
            for (vr, i) in pairs {
                d[vr as usize] = i;
            }
            VrMap::Dense(d)
        } else {
            VrMap::Sorted(pairs)
        }
    }

    #[inline]
    fn get(&self, vr: u32) -> Option<usize> {
        match self {
            VrMap::Dense(d) => d
                .get(vr as usize)
                .copied()
                .filter(|i| *i != NONE)
                .map(|i| i as usize),
            VrMap::Sorted(s) => s
                .binary_search_by_key(&vr, |p| p.0)
                .ok()
                .map(|k| s[k].1 as usize),
        }
    }
}

/// Per-model-type data: the GUID, the index and the settability masks. Built on the first
/// `fmi2Instantiate` into the [`TypeCache`] the export macro declares.
#[derive(Debug)]
pub struct TypeData {
    pub table: &'static ModelTable,
    pub guid: String,
    pub guid_hash: u64,
    maps: [VrMap; 4],
    /// Per variable: the states (bit mask) in which the master may set it.
    set_masks: Vec<u16>,
}

impl TypeData {
    /// Builds the data; errors on a value reference used twice within one base type.
    pub fn new(table: &'static ModelTable) -> Result<TypeData, String> {
        let mut pairs: [Vec<(u32, u32)>; 4] = Default::default();
        for (i, v) in table.variables.iter().enumerate() {
            pairs[Base::of(v) as usize].push((v.vr, i as u32));
        }
        for (b, p) in pairs.iter_mut().enumerate() {
            p.sort_unstable();
            if let Some(w) = p.windows(2).find(|w| w[0].0 == w[1].0) {
                return Err(format!(
                    "model table {}: value reference {} used twice in the {} space ({} and {})",
                    table.model_identifier,
                    w[0].0,
                    [Base::Real, Base::Integer, Base::Boolean, Base::String][b].name(),
                    table.variables[w[0].1 as usize].name,
                    table.variables[w[1].1 as usize].name,
                ));
            }
        }
        let [r, i, b, s] = pairs;
        let guid = model_description::guid(table);
        Ok(TypeData {
            table,
            guid_hash: crate::bytes::fnv1a(guid.as_bytes()),
            guid,
            maps: [
                VrMap::build(r),
                VrMap::build(i),
                VrMap::build(b),
                VrMap::build(s),
            ],
            set_masks: table.variables.iter().map(set_mask).collect(),
        })
    }

    /// The variable of base type `base` with value reference `vr`.
    #[inline]
    pub fn lookup(&self, base: Base, vr: u32) -> Result<Var, ModelError> {
        match self.maps[base as usize].get(vr) {
            Some(index) => Ok(Var {
                index,
                vr,
                def: &self.table.variables[index],
            }),
            None => Err(unknown_vr(base, vr)),
        }
    }

    /// The states (bit mask) in which `var` may be set.
    #[inline]
    pub fn set_mask(&self, var: Var) -> u16 {
        self.set_masks[var.index]
    }
}

/// Out of line: the lookup runs on every value a master reads or writes.
#[cold]
#[inline(never)]
fn unknown_vr(base: Base, vr: u32) -> ModelError {
    ModelError::Error(format!(
        "unknown value reference {vr} (no {} variable has it)",
        base.name()
    ))
}

/// Effective `initial` (as written, else the FMI 2.0 default for causality x variability).
fn effective_initial(v: &Variable) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    v.initial.or(match (v.variability, v.causality) {
        (V::Constant, C::Output | C::Local) => Some(Initial::Exact),
        (V::Fixed | V::Tunable, C::Parameter) => Some(Initial::Exact),
        (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(Initial::Calculated),
        (V::Discrete | V::Continuous, C::Output | C::Local) => Some(Initial::Calculated),
        _ => None,
    })
}

/// FMI 2.0.4 section 2.2.7 ("which variables can be set when"), restricted by this project's
/// rule that outputs, calculated parameters, independents and constants are never settable:
/// - Instantiated: inputs, and variables with initial = exact or approx;
/// - InitializationMode: inputs, and variables with initial = exact;
/// - StepComplete / EventMode: inputs and tunable parameters;
/// - ContinuousTimeMode: continuous Real inputs.
fn set_mask(v: &Variable) -> u16 {
    if !ever_settable(v) {
        return 0;
    }
    let input = v.causality == Causality::Input;
    let init = effective_initial(v);
    let mut m = 0;
    if input || matches!(init, Some(Initial::Exact | Initial::Approx)) {
        m |= mask::INSTANTIATED;
    }
    if input || init == Some(Initial::Exact) {
        m |= mask::INIT;
    }
    if input || (v.causality == Causality::Parameter && v.variability == Variability::Tunable) {
        m |= mask::STEP_COMPLETE | mask::EVENT;
    }
    if input && v.variability == Variability::Continuous && matches!(v.kind, Kind::Real { .. }) {
        m |= mask::CONT;
    }
    m
}

pub(crate) fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

pub(crate) fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// The once-per-model-type cache of [`TypeData`]; [`export_fmi2!`](crate::export_fmi2)
/// declares one `static` of it per model type. Unlike a `OnceLock` it can be emptied again
/// ([`TypeCache::release`], from the library's unload hook), so that a library loaded and
/// unloaded again and again does not lose the data of every load.
#[derive(Debug, Default)]
pub struct TypeCache(AtomicPtr<Result<TypeData, String>>);

impl TypeCache {
    pub const fn new() -> TypeCache {
        TypeCache(AtomicPtr::new(null_mut()))
    }

    /// The data, built on first use from `table`.
    pub fn get(
        &'static self,
        table: fn() -> &'static ModelTable,
    ) -> Result<&'static TypeData, &'static str> {
        let mut p = self.0.load(Ordering::Acquire);
        if p.is_null() {
            let new = Box::into_raw(Box::new(TypeData::new(table())));
            p = match self
                .0
                .compare_exchange(null_mut(), new, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => new,
                Err(existing) => {
                    // SAFETY: `new` was never published.
                    drop(unsafe { Box::from_raw(new) });
                    existing
                }
            };
        }
        // SAFETY: a published pointer stays valid until `release`, whose contract excludes
        // any later use.
        unsafe { &*p }.as_ref().map_err(String::as_str)
    }

    /// Frees the data (a later `get` builds it again).
    ///
    /// # Safety
    /// No reference returned by `get` may be used afterwards (no instance alive, no call
    /// running): the library's unload hook.
    pub unsafe fn release(&self) {
        let p = self.0.swap(null_mut(), Ordering::AcqRel);
        if !p.is_null() {
            // SAFETY: `p` came from `Box::into_raw` in `get` and was unpublished by the swap, so
            // it is freed once; no reference from `get` is used again (this function's contract).
            drop(unsafe { Box::from_raw(p) });
        }
    }
}
