//! Consistency checks of a table, run before anything is generated from it.

use std::collections::{HashMap, HashSet};

use crate::attrs::BaseType;
use crate::structure;
use crate::table::{Causality, Initial, Kind, ModelTable, Start, Variability, Variable};

/// True if `name` is a legal FMI 2.0 name under `variableNamingConvention="structured"`
/// (FMI 2.0.4 section 2.2.9): `a.b[1,2].c`, `der(x)`, `der(x,2)`, `'quoted name'`.
pub fn is_structured_name(name: &str) -> bool {
    fn unsigned(s: &[u8], mut i: usize) -> Option<usize> {
        let start = i;
        while i < s.len() && s[i].is_ascii_digit() {
            i += 1;
        }
        (i > start).then_some(i)
    }
    fn bname(s: &[u8], mut i: usize) -> Option<usize> {
        match s.get(i)? {
            b'\'' => {
                i += 1;
                let start = i;
                while i < s.len() && s[i] != b'\'' {
                    if s[i] == b'\\' {
                        i += 1; // escape: take the next character as is
                        if i >= s.len() {
                            return None;
                        }
                    } else if !(s[i].is_ascii_graphic() || s[i] == b' ') || s[i] == b'"' {
                        return None;
                    }
                    i += 1;
                }
                (i < s.len() && i > start).then_some(i + 1)
            }
            c if c.is_ascii_alphabetic() || *c == b'_' => {
                i += 1;
                while i < s.len() && (s[i].is_ascii_alphanumeric() || s[i] == b'_') {
                    i += 1;
                }
                Some(i)
            }
            _ => None,
        }
    }
    fn identifier(s: &[u8], mut i: usize) -> Option<usize> {
        loop {
            i = bname(s, i)?;
            if s.get(i) == Some(&b'[') {
                i = unsigned(s, i + 1)?;
                while s.get(i) == Some(&b',') {
                    i = unsigned(s, i + 1)?;
                }
                if s.get(i) != Some(&b']') {
                    return None;
                }
                i += 1;
            }
            if s.get(i) == Some(&b'.') {
                i += 1;
            } else {
                return Some(i);
            }
        }
    }
    let s = name.as_bytes();
    if let Some(inner) = name.strip_prefix("der(").and_then(|r| r.strip_suffix(')')) {
        let t = inner.as_bytes();
        return match identifier(t, 0) {
            Some(i) if i == t.len() => true,
            Some(i) if t[i] == b',' => unsigned(t, i + 1) == Some(t.len()),
            _ => false,
        };
    }
    identifier(s, 0) == Some(s.len())
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The (causality, variability, initial) combinations FMI 2.0.4 section 2.2.7 allows, with
/// `initial` as effective value (written or defaulted).
fn legal_combination(c: Causality, v: Variability, i: Option<Initial>) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => i == Some(I::Exact),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => {
            matches!(i, Some(I::Approx | I::Calculated))
        }
        (C::Input, V::Discrete | V::Continuous) => i == Some(I::Exact),
        (C::Output | C::Local, V::Constant) => i == Some(I::Exact),
        (C::Output, V::Discrete | V::Continuous) => i.is_some(),
        (C::Local, V::Fixed | V::Tunable) => matches!(i, Some(I::Approx | I::Calculated)),
        (C::Local, V::Discrete | V::Continuous) => i.is_some(),
        (C::Independent, V::Continuous) => i.is_none(),
        _ => false,
    }
}

fn start_matches(kind: &Kind, start: &Start) -> bool {
    matches!(
        (kind, start),
        (_, Start::None)
            | (Kind::Real { .. }, Start::Real(_))
            | (
                Kind::Integer { .. } | Kind::Enumeration { .. },
                Start::Integer(_)
            )
            | (Kind::Boolean, Start::Boolean(_))
            | (Kind::String, Start::String(_))
    )
}

fn check_variable(table: &ModelTable, v: &Variable, p: &mut Vec<String>) {
    let n = v.name;
    let initial = v.effective_initial();
    if v.causality == Causality::Independent && v.initial.is_some() {
        p.push(format!(
            "variable {n}: an independent variable must not have `initial`"
        ));
    } else if !legal_combination(v.causality, v.variability, initial) {
        p.push(format!(
            "variable {n}: causality {} with variability {} and initial {} is not allowed by FMI 2.0",
            v.causality.as_str(),
            v.variability.as_str(),
            initial.map_or("(none)", Initial::as_str)
        ));
    }
    if v.causality == Causality::Parameter
        && !(matches!(v.variability, Variability::Fixed | Variability::Tunable)
            && initial == Some(Initial::Exact))
    {
        p.push(format!(
            "variable {n}: a parameter must have variability fixed or tunable and initial exact"
        ));
    }
    if v.variability == Variability::Continuous && v.base_type() != BaseType::Real {
        p.push(format!(
            "variable {n}: only Real variables can be continuous"
        ));
    }
    if v.causality == Causality::Independent {
        if v.base_type() != BaseType::Real || v.variability != Variability::Continuous {
            p.push(format!(
                "variable {n}: the independent variable must be a continuous Real"
            ));
        }
        if !v.start.is_none() {
            p.push(format!(
                "variable {n}: the independent variable must not have a start value"
            ));
        }
    }
    if !start_matches(&v.kind, &v.start) {
        p.push(format!(
            "variable {n}: start value {:?} does not match its type {}",
            v.start,
            v.kind.element_name()
        ));
    }
    if v.start.is_none()
        && (v.causality == Causality::Input
            || matches!(initial, Some(Initial::Exact | Initial::Approx)))
    {
        p.push(format!(
            "variable {n}: needs a start value (causality {}, initial {})",
            v.causality.as_str(),
            initial.map_or("(none)", Initial::as_str)
        ));
    }
    if !v.start.is_none() && initial == Some(Initial::Calculated) {
        p.push(format!(
            "variable {n}: initial calculated must not have a start value"
        ));
    }

    match &v.kind {
        Kind::Real {
            unit,
            display_unit,
            min,
            max,
            nominal,
            derivative_of,
        } => {
            match (unit, display_unit) {
                (Some(u), du) => {
                    match table.unit(u) {
                        None => p.push(format!(
                            "variable {n}: unit {u} is not defined in the table's units"
                        )),
                        Some(def) => {
                            if let Some(du) = du {
                                if !def.display_units.iter().any(|(name, _, _)| name == du) {
                                    p.push(format!("variable {n}: display unit {du} is not a display unit of {u}"));
                                }
                            }
                        }
                    }
                }
                (None, Some(du)) => {
                    p.push(format!("variable {n}: display unit {du} without a unit"))
                }
                (None, None) => {}
            }
            for (what, x) in [("min", min), ("max", max), ("nominal", nominal)] {
                if let Some(x) = x {
                    if x.is_nan() {
                        p.push(format!("variable {n}: {what} is NaN"));
                    }
                }
            }
            if let (Some(lo), Some(hi)) = (min, max) {
                if lo > hi {
                    p.push(format!("variable {n}: min {lo} > max {hi}"));
                }
            }
            if let Some(nom) = nominal {
                if !(nom.is_finite() && *nom > 0.0) {
                    p.push(format!(
                        "variable {n}: nominal {nom} must be finite and > 0"
                    ));
                }
            }
            if let Start::Real(s) = v.start {
                if s.is_nan() {
                    p.push(format!("variable {n}: start is NaN"));
                }
                if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                    p.push(format!("variable {n}: start {s} is outside [min, max]"));
                }
            }
            if let Some(state_vr) = derivative_of {
                match table.real(*state_vr) {
                    None => p.push(format!(
                        "variable {n}: derivative_of {state_vr} is not the vr of a Real variable"
                    )),
                    Some((_, state)) => {
                        if state.vr == v.vr {
                            p.push(format!(
                                "variable {n}: is declared the derivative of itself"
                            ));
                        }
                        if state.variability != Variability::Continuous {
                            p.push(format!(
                                "variable {n}: its state {} is not continuous",
                                state.name
                            ));
                        }
                    }
                }
                if v.variability != Variability::Continuous {
                    p.push(format!(
                        "variable {n}: a state derivative must be continuous"
                    ));
                }
            }
        }
        Kind::Integer { min, max } => {
            if let (Some(lo), Some(hi)) = (min, max) {
                if lo > hi {
                    p.push(format!("variable {n}: min {lo} > max {hi}"));
                }
            }
            if let Start::Integer(s) = v.start {
                if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                    p.push(format!("variable {n}: start {s} is outside [min, max]"));
                }
            }
        }
        Kind::Enumeration { type_name } => match table.enumeration(type_name) {
            None => p.push(format!(
                "variable {n}: enumeration {type_name} is not defined in the table's enumerations"
            )),
            Some(e) => {
                if let Start::Integer(s) = v.start {
                    if !e.items.iter().any(|(_, value, _)| *value == s) {
                        p.push(format!(
                            "variable {n}: start {s} is not an item of enumeration {type_name}"
                        ));
                    }
                }
            }
        },
        Kind::Boolean | Kind::String => {}
    }
}

fn check_structure(table: &ModelTable, p: &mut Vec<String>) {
    let var = |i: usize| &table.variables[i];
    let states: HashSet<u32> = table
        .variables
        .iter()
        .filter_map(Variable::derivative_of)
        .collect();
    let dep_ok = |vr: u32| {
        table.real(vr).is_some_and(|(_, v)| {
            matches!(v.causality, Causality::Input | Causality::Independent)
                || states.contains(&v.vr)
        })
    };

    let mut seen = HashSet::new();
    for d in &table.outputs {
        let matching: Vec<&Variable> = table
            .variables
            .iter()
            .filter(|v| v.vr == d.vr && v.causality == Causality::Output)
            .collect();
        if matching.is_empty() {
            p.push(format!(
                "outputs: vr {} is not the vr of an output variable",
                d.vr
            ));
        } else if matching.len() > 1 && !matching.iter().any(|v| v.base_type() == BaseType::Real) {
            p.push(format!(
                "outputs: vr {} is ambiguous (several non-Real outputs have it)",
                d.vr
            ));
        }
        if !seen.insert(d.vr) {
            p.push(format!("outputs: vr {} is listed twice", d.vr));
        }
        for &on in d.depends_on.iter().flatten() {
            if !dep_ok(on) {
                p.push(format!("outputs: vr {}: dependency {on} is not the vr of a Real input, state or independent variable", d.vr));
            }
        }
    }
    if !table.outputs.is_empty() {
        let listed: HashSet<usize> = structure::outputs(table).iter().map(|u| u.index).collect();
        for (i, v) in table.variables.iter().enumerate() {
            if v.causality == Causality::Output && !listed.contains(&i) {
                p.push(format!(
                    "outputs: output variable {} (vr {}) is not listed",
                    v.name, v.vr
                ));
            }
        }
    }

    let mut seen = HashSet::new();
    for d in &table.derivatives {
        match table.real(d.vr) {
            Some((_, v)) if v.derivative_of().is_some() => {}
            _ => p.push(format!(
                "derivatives: vr {} is not the vr of a Real variable with derivative_of",
                d.vr
            )),
        }
        if !seen.insert(d.vr) {
            p.push(format!("derivatives: vr {} is listed twice", d.vr));
        }
        for &on in d.depends_on.iter().flatten() {
            if !dep_ok(on) {
                p.push(format!("derivatives: vr {}: dependency {on} is not the vr of a Real input, state or independent variable", d.vr));
            }
        }
    }
    if !table.derivatives.is_empty() {
        for v in table
            .variables
            .iter()
            .filter(|v| v.derivative_of().is_some())
        {
            if !seen.contains(&v.vr) {
                p.push(format!(
                    "derivatives: derivative {} (vr {}) is not listed",
                    v.name, v.vr
                ));
            }
        }
    }
    let mut state_of: HashMap<u32, &str> = HashMap::new();
    for v in table.variables.iter() {
        if let Some(s) = v.derivative_of() {
            if let Some(other) = state_of.insert(s, v.name) {
                p.push(format!(
                    "variables {other} and {}: both are the derivative of vr {s}",
                    v.name
                ));
            }
        }
    }

    if !table.initial_unknowns.is_empty() {
        for d in &table.initial_unknowns {
            if !table.variables.iter().any(|v| v.vr == d.vr) {
                p.push(format!(
                    "initial_unknowns: vr {} is not the vr of any variable",
                    d.vr
                ));
            }
            for &on in d.depends_on.iter().flatten() {
                if table.real(on).is_none() {
                    p.push(format!(
                        "initial_unknowns: vr {}: dependency {on} is not the vr of a Real variable",
                        d.vr
                    ));
                }
            }
        }
        let given: HashSet<usize> = structure::initial_unknowns(table)
            .iter()
            .map(|u| u.index)
            .collect();
        let required: HashSet<usize> = structure::required_initial_unknowns(table)
            .into_iter()
            .collect();
        let mut missing: Vec<&str> = required.difference(&given).map(|&i| var(i).name).collect();
        let mut extra: Vec<&str> = given.difference(&required).map(|&i| var(i).name).collect();
        missing.sort_unstable();
        extra.sort_unstable();
        if !missing.is_empty() {
            p.push(format!(
                "initial_unknowns: FMI 2.0 requires {} to be listed",
                missing.join(", ")
            ));
        }
        if !extra.is_empty() {
            p.push(format!(
                "initial_unknowns: {} must not be listed",
                extra.join(", ")
            ));
        }
    }
}

/// Checks a table for everything that would make its FMU invalid or inconsistent. Returns all
/// problems found, one per line.
pub fn check_table(table: &ModelTable) -> Result<(), String> {
    let mut p: Vec<String> = Vec::new();

    if table.model_name.trim().is_empty() {
        p.push("model_name is empty".into());
    }
    if !is_c_identifier(table.model_identifier) {
        p.push(format!(
            "model_identifier {:?} is not a C identifier",
            table.model_identifier
        ));
    }
    if !table.capabilities.co_simulation && !table.capabilities.model_exchange {
        p.push("capabilities: neither co_simulation nor model_exchange".into());
    }
    let d = &table.default_experiment;
    if ![d.start_time, d.stop_time, d.tolerance, d.step_size]
        .iter()
        .all(|x| x.is_finite())
    {
        p.push("default_experiment: values must be finite".into());
    }
    if d.stop_time <= d.start_time {
        p.push(format!(
            "default_experiment: stop_time {} <= start_time {}",
            d.stop_time, d.start_time
        ));
    }
    if d.tolerance <= 0.0 || d.step_size <= 0.0 {
        p.push("default_experiment: tolerance and step_size must be > 0".into());
    }

    let mut names = HashSet::new();
    for u in &table.units {
        if u.name.is_empty() || !names.insert(u.name) {
            p.push(format!(
                "units: unit name {:?} is empty or not unique",
                u.name
            ));
        }
        if !(u.factor.is_finite() && u.factor != 0.0 && u.offset.is_finite()) {
            p.push(format!(
                "units: unit {}: factor must be finite and non-zero, offset finite",
                u.name
            ));
        }
        let mut du = HashSet::new();
        for (name, factor, offset) in &u.display_units {
            if name.is_empty() || !du.insert(*name) {
                p.push(format!(
                    "units: unit {}: display unit {name:?} is empty or not unique",
                    u.name
                ));
            }
            if !(factor.is_finite() && *factor != 0.0 && offset.is_finite()) {
                p.push(format!(
                    "units: display unit {name}: factor must be finite and non-zero, offset finite"
                ));
            }
        }
    }
    let mut names = HashSet::new();
    for e in &table.enumerations {
        if e.name.is_empty() || !names.insert(e.name) {
            p.push(format!(
                "enumerations: name {:?} is empty or not unique",
                e.name
            ));
        }
        if e.items.is_empty() {
            p.push(format!("enumerations: {} has no items", e.name));
        }
        let (mut items, mut values) = (HashSet::new(), HashSet::new());
        for (name, value, _) in &e.items {
            if !items.insert(*name) {
                p.push(format!(
                    "enumerations: {}: item {name} is not unique",
                    e.name
                ));
            }
            if !values.insert(*value) {
                p.push(format!(
                    "enumerations: {}: value {value} is not unique",
                    e.name
                ));
            }
        }
    }

    if table.variables.is_empty() {
        p.push("variables: the table has no variables".into());
    }
    let mut names = HashSet::new();
    let mut vrs: HashMap<(BaseType, u32), &str> = HashMap::new();
    let mut independents = 0;
    for v in &table.variables {
        if !names.insert(v.name) {
            p.push(format!("variable {}: name is not unique", v.name));
        }
        if !is_structured_name(v.name) {
            p.push(format!(
                "variable {:?}: not a legal structured FMI name",
                v.name
            ));
        }
        if let Some(other) = vrs.insert((v.base_type(), v.vr), v.name) {
            p.push(format!(
                "variable {}: vr {} is already used by {other} ({} value references must be unique)",
                v.name,
                v.vr,
                v.base_type().as_str()
            ));
        }
        if v.causality == Causality::Independent {
            independents += 1;
        }
        check_variable(table, v, &mut p);
    }
    if independents > 1 {
        p.push("variables: more than one independent variable".into());
    }
    check_structure(table, &mut p);

    if p.is_empty() {
        Ok(())
    } else {
        Err(p.join("\n"))
    }
}
