//! One declaration per variable: its table entry, its place in `ModelStructure` and how the
//! model reads and writes it. A model builds its [`ModelTable`] and its value-reference
//! dispatch from the same list ([`Declared::new`]), so a variable cannot be declared without
//! an accessor of its kind, nor an output or a derivative without its dependencies.
//!
//! The dispatch is a lookup by [`Var::index`] (the position the layer resolved) and one call
//! through a function pointer: no search and no allocation per call.

use model_description::{Causality, Dependency, Header, Kind, ModelTable, Variable};

use crate::model::{ModelError, Var};

/// Reads a variable of model `M` (the `Var` says which one, for accessors shared by a block
/// of variables).
pub type Get<M, T> = fn(&mut M, Var) -> Result<T, ModelError>;
/// Writes a variable of model `M`; it checks the value itself.
pub type Set<M, T> = fn(&mut M, Var, T) -> Result<(), ModelError>;

/// How a variable is read and, if the model lets it be set, written.
pub enum Access<M> {
    Real {
        get: Get<M, f64>,
        set: Option<Set<M, f64>>,
    },
    /// Integer and Enumeration variables.
    Integer {
        get: Get<M, i32>,
        set: Option<Set<M, i32>>,
    },
    Boolean {
        get: Get<M, bool>,
        set: Option<Set<M, bool>>,
    },
}

// Function pointers: copyable whatever `M` is (a derive would ask `M: Clone`).
impl<M> Clone for Access<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Access<M> {}

impl<M> Access<M> {
    /// Read only (an output, a local, a calculated value).
    pub fn real(get: Get<M, f64>) -> Self {
        Access::Real { get, set: None }
    }
    // `const`: a model may keep the accessor of a block of variables in a constant.
    pub const fn real_settable(get: Get<M, f64>, set: Set<M, f64>) -> Self {
        Access::Real {
            get,
            set: Some(set),
        }
    }
    pub fn integer_settable(get: Get<M, i32>, set: Set<M, i32>) -> Self {
        Access::Integer {
            get,
            set: Some(set),
        }
    }
    pub fn boolean(get: Get<M, bool>) -> Self {
        Access::Boolean { get, set: None }
    }
    pub fn boolean_settable(get: Get<M, bool>, set: Set<M, bool>) -> Self {
        Access::Boolean {
            get,
            set: Some(set),
        }
    }

    /// Whether the accessor serves the variable's base type.
    fn serves(&self, kind: &Kind) -> bool {
        matches!(
            (self, kind),
            (Access::Real { .. }, Kind::Real { .. })
                | (
                    Access::Integer { .. },
                    Kind::Integer { .. } | Kind::Enumeration { .. }
                )
                | (Access::Boolean { .. }, Kind::Boolean)
        )
    }
}

/// The accessor of a settable Real kept in one place of the model (an [`Access::Real`]): read
/// as it is; written after [`check_real`](crate::check_real) (finite, within the variable's
/// `min`/`max`), then the assignments after the `;`, which drop what the old value built.
///
/// `settable_real!(|m, var| m.inputs[var.index]; m.plan = None)` names the model and the
/// [`Var`] as the closures of [`Get`] and [`Set`] do; the place may use both.
#[macro_export]
macro_rules! settable_real {
    (|$m:ident, $var:ident| $place:expr $(; $($stale:expr);+)?) => {
        $crate::Access::real_settable(
            |$m, $var| {
                let _ = $var;
                Ok($place)
            },
            |$m, $var, value| {
                $crate::check_real($var, value)?;
                $place = value;
                $($($stale;)+)?
                Ok(())
            },
        )
    };
}

/// One variable: what the model description says of it, what it depends on (outputs and
/// derivatives: the value references of the Real inputs and states, `None` for "everything";
/// ignored for other variables) and its accessor.
pub struct Decl<M> {
    pub variable: Variable,
    pub depends_on: Option<Vec<u32>>,
    pub access: Access<M>,
}

impl<M> Decl<M> {
    /// A variable that is no unknown of `ModelStructure` (an input, a parameter, a local).
    pub fn new(variable: Variable, access: Access<M>) -> Self {
        Decl {
            variable,
            depends_on: None,
            access,
        }
    }

    /// An output or a derivative and the value references it depends on.
    pub fn unknown(variable: Variable, depends_on: Vec<u32>, access: Access<M>) -> Self {
        Decl {
            variable,
            depends_on: Some(depends_on),
            access,
        }
    }

    /// The same variable with its dependencies replaced (a model that re-exports another's
    /// output and computes it differently).
    pub fn depending_on(mut self, depends_on: Vec<u32>) -> Self {
        self.depends_on = Some(depends_on);
        self
    }

    /// The same variable read and written by `access` (a model that re-exports another's).
    pub fn with_access<N>(self, access: Access<N>) -> Decl<N> {
        Decl {
            variable: self.variable,
            depends_on: self.depends_on,
            access,
        }
    }
}

/// A model's table and the accessors of its variables, position by position.
pub struct Declared<M> {
    pub table: ModelTable,
    access: Vec<Access<M>>,
}

impl<M> Declared<M> {
    /// The table of `header` and the declared variables (in declaration order; the outputs
    /// with their dependencies in value-reference order, the derivatives in declaration
    /// order), and the dispatch.
    ///
    /// # Panics
    /// If an accessor does not serve its variable's kind: a declaration error, found at the
    /// first build of the table (in every test of the model).
    pub fn new(decls: Vec<Decl<M>>, header: Header) -> Self {
        let mut variables = Vec::with_capacity(decls.len());
        let (mut outputs, mut derivatives) = (vec![], vec![]);
        let mut access = Vec::with_capacity(decls.len());
        for d in decls {
            let v = &d.variable;
            assert!(
                d.access.serves(&v.kind),
                "{}: its accessor is of another kind",
                v.name
            );
            let unknown = || Dependency {
                vr: v.vr,
                depends_on: d.depends_on.clone(),
            };
            if v.causality == Causality::Output {
                outputs.push(unknown());
            } else if matches!(
                v.kind,
                Kind::Real {
                    derivative_of: Some(_),
                    ..
                }
            ) {
                derivatives.push(unknown());
            }
            access.push(d.access);
            variables.push(d.variable);
        }
        // Stable: a Boolean output sharing a Real output's vr keeps its declared place.
        outputs.sort_by_key(|d| d.vr);
        Declared {
            table: ModelTable::new(header, variables, outputs, derivatives),
            access,
        }
    }

    // Each accessor's result is returned straight through (a tail call): wrapping it first
    // (an `Option<Result<..>>`) made the caller copy it back from the stack, a stalled load
    // that tripled the cost of a get. `missing` words the error for a variable without an
    // accessor of the kind asked (the layer's checks make that unreachable from a master).

    /// The value of a Real variable.
    #[inline]
    pub fn get_real(
        &self,
        m: &mut M,
        var: Var,
        missing: impl FnOnce(Var) -> ModelError,
    ) -> Result<f64, ModelError> {
        match self.access.get(var.index) {
            Some(Access::Real { get, .. }) => get(m, var),
            _ => Err(missing(var)),
        }
    }

    /// Sets a Real variable.
    #[inline]
    pub fn set_real(
        &self,
        m: &mut M,
        var: Var,
        value: f64,
        missing: impl FnOnce(Var) -> ModelError,
    ) -> Result<(), ModelError> {
        match self.access.get(var.index) {
            Some(Access::Real { set: Some(set), .. }) => set(m, var, value),
            _ => Err(missing(var)),
        }
    }

    /// The value of an Integer or Enumeration variable.
    #[inline]
    pub fn get_integer(
        &self,
        m: &mut M,
        var: Var,
        missing: impl FnOnce(Var) -> ModelError,
    ) -> Result<i32, ModelError> {
        match self.access.get(var.index) {
            Some(Access::Integer { get, .. }) => get(m, var),
            _ => Err(missing(var)),
        }
    }

    /// Sets an Integer or Enumeration variable.
    #[inline]
    pub fn set_integer(
        &self,
        m: &mut M,
        var: Var,
        value: i32,
        missing: impl FnOnce(Var) -> ModelError,
    ) -> Result<(), ModelError> {
        match self.access.get(var.index) {
            Some(Access::Integer { set: Some(set), .. }) => set(m, var, value),
            _ => Err(missing(var)),
        }
    }

    /// The value of a Boolean variable.
    #[inline]
    pub fn get_boolean(
        &self,
        m: &mut M,
        var: Var,
        missing: impl FnOnce(Var) -> ModelError,
    ) -> Result<bool, ModelError> {
        match self.access.get(var.index) {
            Some(Access::Boolean { get, .. }) => get(m, var),
            _ => Err(missing(var)),
        }
    }

    /// Sets a Boolean variable.
    #[inline]
    pub fn set_boolean(
        &self,
        m: &mut M,
        var: Var,
        value: bool,
        missing: impl FnOnce(Var) -> ModelError,
    ) -> Result<(), ModelError> {
        match self.access.get(var.index) {
            Some(Access::Boolean { set: Some(set), .. }) => set(m, var, value),
            _ => Err(missing(var)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::{real_variable, Initial, Start, Variability};

    /// A model of two numbers: an input `u` and a flag.
    struct Two {
        u: f64,
        flag: bool,
    }

    fn boolean(name: &'static str, vr: u32, causality: Causality) -> Variable {
        Variable {
            name,
            vr,
            causality,
            variability: Variability::Discrete,
            initial: Some(Initial::Calculated),
            kind: Kind::Boolean,
            start: Start::None,
            description: "".into(),
            source: "",
        }
    }

    fn real(name: &'static str, vr: u32, causality: Causality) -> Variable {
        let start = match causality {
            Causality::Input => Start::Real(0.0),
            _ => Start::None,
        };
        real_variable(name, vr, causality, Variability::Continuous, "", start, "")
    }

    fn header() -> Header {
        let t = model_description::sample_table();
        Header {
            name: "Two",
            description: "",
            provenance: model_description::provenance!(),
            capabilities: t.capabilities,
            default_experiment: t.default_experiment,
            enumerations: vec![],
        }
    }

    fn declared() -> Declared<Two> {
        let decls = vec![
            Decl::new(
                real("u", 0, Causality::Input),
                Access::real_settable(
                    |m: &mut Two, _| Ok(m.u),
                    |m, _, x| {
                        m.u = x;
                        Ok(())
                    },
                ),
            ),
            // Declared before `y` but with the larger vr: ModelStructure lists it after.
            Decl::unknown(
                boolean("positive", 7, Causality::Output),
                vec![0],
                Access::boolean(|m, _| Ok(m.u > 0.0 || m.flag)),
            ),
            Decl::unknown(
                real("y", 3, Causality::Output),
                vec![0],
                Access::real(|m, _| Ok(2.0 * m.u)),
            ),
        ];
        Declared::new(decls, header())
    }

    fn var(d: &'static Declared<Two>, name: &str) -> Var {
        let (index, def) = d
            .table
            .variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
            .unwrap();
        Var {
            index,
            vr: def.vr,
            def,
        }
    }

    #[test]
    fn the_table_keeps_the_declaration_order_and_lists_outputs_by_vr() {
        let d = declared();
        let names: Vec<_> = d.table.variables.iter().map(|v| v.name).collect();
        assert_eq!(names, ["u", "positive", "y"]);
        let outputs: Vec<_> = d.table.outputs.iter().map(|o| o.vr).collect();
        assert_eq!(outputs, [3, 7]);
        assert_eq!(d.table.outputs[0].depends_on, Some(vec![0]));
        assert!(d.table.derivatives.is_empty());
    }

    #[test]
    fn the_dispatch_goes_to_the_accessor_of_the_variable_and_kind() {
        let d: &'static Declared<Two> = Box::leak(Box::new(declared()));
        let mut m = Two {
            u: 0.0,
            flag: false,
        };
        let (u, y, positive) = (var(d, "u"), var(d, "y"), var(d, "positive"));
        let missing = |v: Var| ModelError::error(format!("none for {}", v.name()));
        d.set_real(&mut m, u, 1.5, missing).unwrap();
        assert_eq!(m.u, 1.5);
        assert_eq!(d.get_real(&mut m, y, missing).unwrap(), 3.0);
        assert!(d.get_boolean(&mut m, positive, missing).unwrap());
        // Read only, or another kind: no accessor, the caller's error.
        fn none<T: std::fmt::Debug>(r: Result<T, ModelError>) -> String {
            r.unwrap_err().to_string()
        }
        assert_eq!(none(d.set_real(&mut m, y, 1.0, missing)), "none for y");
        assert_eq!(none(d.get_integer(&mut m, u, missing)), "none for u");
        assert_eq!(
            none(d.get_real(&mut m, positive, missing)),
            "none for positive"
        );
        assert_eq!(
            none(d.set_boolean(&mut m, positive, true, missing)),
            "none for positive"
        );
        assert_eq!(m.u, 1.5);
    }

    #[test]
    fn a_settable_real_checks_the_value_then_drops_what_is_stale() {
        let access: Access<Two> = crate::settable_real!(|m, var| m.u; m.flag = false);
        let decls = vec![Decl::new(real("u", 0, Causality::Input), access)];
        let d: &'static Declared<Two> = Box::leak(Box::new(Declared::new(decls, header())));
        let mut m = Two { u: 0.0, flag: true };
        let u = var(d, "u");
        let missing = |v: Var| ModelError::error(format!("none for {}", v.name()));
        d.set_real(&mut m, u, 2.5, missing).unwrap();
        assert_eq!((m.u, m.flag), (2.5, false));
        m.flag = true;
        let refused = d.set_real(&mut m, u, f64::NAN, missing).unwrap_err();
        assert_eq!(refused.to_string(), "u (vr 0) = NaN is not a finite number");
        assert_eq!(
            (m.u, m.flag),
            (2.5, true),
            "a refused value changes nothing"
        );
        assert_eq!(d.get_real(&mut m, u, missing).unwrap(), 2.5);
    }

    #[test]
    #[should_panic(expected = "u: its accessor is of another kind")]
    fn an_accessor_of_another_kind_is_refused_at_the_build() {
        let decls = vec![Decl::new(
            real("u", 0, Causality::Input),
            Access::boolean(|m: &mut Two, _| Ok(m.flag)),
        )];
        let _ = Declared::new(decls, header());
    }
}
