//! `ModelStructure` resolved to ModelVariables positions (shared by the XML writer and the
//! checker, so that both see the same thing).

use crate::attrs::BaseType;
use crate::table::{Causality, Dependency, Initial, ModelTable};

/// One `<Unknown>`: the 0-based position of the variable in `ModelTable::variables`, and the
/// positions it depends on (`None`: no `dependencies` attribute, i.e. depends on everything).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResolvedUnknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
}

/// The variable an unknown's vr names: the Real variable with that vr if there is one, else
/// the only variable of another base type with that vr; `filter` narrows the candidates.
fn resolve_vr(table: &ModelTable, vr: u32, filter: impl Fn(Causality) -> bool) -> Option<usize> {
    let candidates: Vec<usize> = table
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.vr == vr && filter(v.causality))
        .map(|(i, _)| i)
        .collect();
    candidates
        .iter()
        .copied()
        .find(|&i| table.variables[i].base_type() == BaseType::Real)
        .or_else(|| (candidates.len() == 1).then(|| candidates[0]))
}

/// Dependencies given as vrs of Real variables, as sorted, de-duplicated positions; vrs that
/// name no Real variable are dropped (and reported by `check_table`).
fn resolve_deps(table: &ModelTable, deps: &Option<Vec<u32>>) -> Option<Vec<usize>> {
    deps.as_ref().map(|vrs| {
        let mut out: Vec<usize> = vrs
            .iter()
            .filter_map(|&vr| table.real(vr).map(|(i, _)| i))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    })
}

fn resolve_list(
    table: &ModelTable,
    list: &[Dependency],
    filter: impl Fn(Causality) -> bool + Copy,
) -> Vec<ResolvedUnknown> {
    list.iter()
        .filter_map(|d| {
            Some(ResolvedUnknown {
                index: resolve_vr(table, d.vr, filter)?,
                dependencies: resolve_deps(table, &d.depends_on),
            })
        })
        .collect()
}

/// `ModelStructure/Outputs`: `table.outputs`, or, if that is empty, every output variable in
/// table order with no `dependencies` attribute.
pub fn outputs(table: &ModelTable) -> Vec<ResolvedUnknown> {
    if table.outputs.is_empty() {
        return table
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(index, _)| ResolvedUnknown {
                index,
                dependencies: None,
            })
            .collect();
    }
    resolve_list(table, &table.outputs, |c| c == Causality::Output)
}

/// `ModelStructure/Derivatives`: `table.derivatives` (vrs of Real derivative variables), or,
/// if that is empty, every Real variable with `derivative_of` in table order.
pub fn derivatives(table: &ModelTable) -> Vec<ResolvedUnknown> {
    if table.derivatives.is_empty() {
        return table
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.derivative_of().is_some())
            .map(|(index, _)| ResolvedUnknown {
                index,
                dependencies: None,
            })
            .collect();
    }
    table
        .derivatives
        .iter()
        .filter_map(|d| {
            Some(ResolvedUnknown {
                index: table.real(d.vr)?.0,
                dependencies: resolve_deps(table, &d.depends_on),
            })
        })
        .collect()
}

/// The positions FMI 2.0.4 section 2.2.8 requires in `InitialUnknowns`: outputs with initial
/// approx or calculated, calculated parameters, and the continuous states and state
/// derivatives with initial approx or calculated. Sorted.
pub fn required_initial_unknowns(table: &ModelTable) -> Vec<usize> {
    let not_exact = |i: usize| {
        matches!(
            table.variables[i].effective_initial(),
            Some(Initial::Approx | Initial::Calculated)
        )
    };
    let mut out: Vec<usize> = Vec::new();
    for (i, v) in table.variables.iter().enumerate() {
        if (v.causality == Causality::Output && not_exact(i))
            || v.causality == Causality::CalculatedParameter
        {
            out.push(i);
        }
    }
    for d in derivatives(table) {
        if not_exact(d.index) {
            out.push(d.index);
        }
        if let Some((s, _)) = table.variables[d.index]
            .derivative_of()
            .and_then(|vr| table.real(vr))
        {
            if not_exact(s) {
                out.push(s);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// `ModelStructure/InitialUnknowns`, sorted by position as FMI 2.0 requires: `table.initial_unknowns`,
/// or, if that is empty, [`required_initial_unknowns`] with no `dependencies` attribute.
pub fn initial_unknowns(table: &ModelTable) -> Vec<ResolvedUnknown> {
    let mut list = if table.initial_unknowns.is_empty() {
        required_initial_unknowns(table)
            .into_iter()
            .map(|index| ResolvedUnknown {
                index,
                dependencies: None,
            })
            .collect()
    } else {
        // Inputs, parameters and the independent variable are knowns, never initial unknowns.
        resolve_list(table, &table.initial_unknowns, |c| {
            !matches!(
                c,
                Causality::Input | Causality::Parameter | Causality::Independent
            )
        })
    };
    list.sort_by_key(|u| u.index);
    list.dedup_by_key(|u| u.index);
    list
}
