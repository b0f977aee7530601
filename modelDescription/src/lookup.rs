//! Value-reference lookups for the FMI layer.
//!
//! [`VrIndex`] is built once from a table (e.g. in a `OnceLock` next to the FMU's
//! `model_table()`) and answers `vr -> variable` in O(1) per base type. The `ModelTable`
//! methods of the same names scan the table (O(n)) and are meant for tools and tests.

use std::collections::HashMap;

use crate::attrs::BaseType;
use crate::table::{ModelTable, Variable};

/// Per-base-type maps from value reference to the position of the variable in
/// [`ModelTable::variables`] (0-based; the ModelVariables index in the XML is this + 1).
#[derive(Debug, Clone)]
pub struct VrIndex<'t> {
    table: &'t ModelTable,
    maps: [HashMap<u32, usize>; 4],
}

fn slot(base: BaseType) -> usize {
    match base {
        BaseType::Real => 0,
        BaseType::Integer => 1,
        BaseType::Boolean => 2,
        BaseType::String => 3,
    }
}

impl<'t> VrIndex<'t> {
    /// Builds the index. If a value reference is used twice within one base type (which
    /// [`crate::check_table`] rejects), the first variable wins.
    pub fn new(table: &'t ModelTable) -> Self {
        let mut maps: [HashMap<u32, usize>; 4] = Default::default();
        for (i, v) in table.variables.iter().enumerate() {
            maps[slot(v.base_type())].entry(v.vr).or_insert(i);
        }
        VrIndex { table, maps }
    }

    /// The table this index was built from.
    pub fn table(&self) -> &'t ModelTable {
        self.table
    }

    /// The variable of base type `base` with value reference `vr`, and its position.
    pub fn get(&self, base: BaseType, vr: u32) -> Option<(usize, &'t Variable)> {
        let i = *self.maps[slot(base)].get(&vr)?;
        Some((i, &self.table.variables[i]))
    }

    /// The Real variable with value reference `vr`.
    pub fn real(&self, vr: u32) -> Option<(usize, &'t Variable)> {
        self.get(BaseType::Real, vr)
    }

    /// The Integer *or Enumeration* variable with value reference `vr` (both are accessed with
    /// `fmi2GetInteger`/`fmi2SetInteger`).
    pub fn integer(&self, vr: u32) -> Option<(usize, &'t Variable)> {
        self.get(BaseType::Integer, vr)
    }

    /// The Boolean variable with value reference `vr`.
    pub fn boolean(&self, vr: u32) -> Option<(usize, &'t Variable)> {
        self.get(BaseType::Boolean, vr)
    }

    /// The String variable with value reference `vr`.
    pub fn string(&self, vr: u32) -> Option<(usize, &'t Variable)> {
        self.get(BaseType::String, vr)
    }

    /// Number of variables of base type `base`.
    pub fn count(&self, base: BaseType) -> usize {
        self.maps[slot(base)].len()
    }
}

impl ModelTable {
    /// Builds a [`VrIndex`] of this table.
    pub fn vr_index(&self) -> VrIndex<'_> {
        VrIndex::new(self)
    }

    /// The variable of base type `base` with value reference `vr` and its position (O(n) scan).
    pub fn find(&self, base: BaseType, vr: u32) -> Option<(usize, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.vr == vr && v.base_type() == base)
    }

    /// The Real variable with value reference `vr` (O(n); use [`VrIndex`] on hot paths).
    pub fn real(&self, vr: u32) -> Option<(usize, &Variable)> {
        self.find(BaseType::Real, vr)
    }

    /// The start value of the Real variable `vr`: the one place an FMU reads its defaults
    /// from, so the XML's start values and the instance's initial values cannot differ.
    /// Panics if there is no such variable with a Real start (a table bug, caught by tests).
    pub fn real_start(&self, vr: u32) -> f64 {
        match self.real(vr).map(|(_, v)| &v.start) {
            Some(crate::table::Start::Real(x)) => *x,
            _ => panic!(
                "{}: no Real variable with a start value at vr {vr}",
                self.model_identifier
            ),
        }
    }

    /// The start value of the Integer variable `vr` (as [`ModelTable::real_start`]).
    /// Panics if there is no such variable with an Integer start (a table bug).
    pub fn integer_start(&self, vr: u32) -> i32 {
        match self.integer(vr).map(|(_, v)| &v.start) {
            Some(crate::table::Start::Integer(x)) => *x,
            _ => panic!(
                "{}: no Integer variable with a start value at vr {vr}",
                self.model_identifier
            ),
        }
    }

    /// The Integer or Enumeration variable with value reference `vr` (O(n)).
    pub fn integer(&self, vr: u32) -> Option<(usize, &Variable)> {
        self.find(BaseType::Integer, vr)
    }

    /// The Boolean variable with value reference `vr` (O(n)).
    pub fn boolean(&self, vr: u32) -> Option<(usize, &Variable)> {
        self.find(BaseType::Boolean, vr)
    }

    /// The String variable with value reference `vr` (O(n)).
    pub fn string(&self, vr: u32) -> Option<(usize, &Variable)> {
        self.find(BaseType::String, vr)
    }

    /// The variable named `name` and its position (O(n)).
    pub fn by_name(&self, name: &str) -> Option<(usize, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
    }

    /// The continuous states in the order of `ModelStructure/Derivatives` (the order of the
    /// state vector of `fmi2GetContinuousStates`): (state position, derivative position).
    pub fn states(&self) -> Vec<(usize, usize)> {
        crate::structure::derivatives(self)
            .into_iter()
            .filter_map(|u| {
                let state_vr = self.variables[u.index].derivative_of()?;
                let (s, _) = self.real(state_vr)?;
                Some((s, u.index))
            })
            .collect()
    }

    /// The enumeration type named `name`.
    pub fn enumeration(&self, name: &str) -> Option<&crate::table::Enumeration> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    /// The unit named `name`.
    pub fn unit(&self, name: &str) -> Option<&crate::table::Unit> {
        self.units.iter().find(|u| u.name == name)
    }

    /// Variables that have a start value, with their positions.
    pub fn variables_with_start(&self) -> impl Iterator<Item = (usize, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| !v.start.is_none())
    }
}
