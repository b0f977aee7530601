//! [`Shared`]: a value that never changes after construction, held behind a reference count.
//!
//! A plant's matrices, the autopilot's design model and a mission's path are fixed for the
//! life of a run, yet every clone of a simulator or a mission (an FMU's roll-back copy before
//! each communication step, a directional-derivative probe) copied them: kilobytes per step.
//! Shared, a clone is a reference-count increment.

use std::ops::Deref;
use std::sync::Arc;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An immutable `T` shared between clones. Compares, prints and serialises as the `T` itself,
/// so a state serialised before it was shared reads the same.
#[derive(Clone)]
pub struct Shared<T>(Arc<T>);

impl<T> Shared<T> {
    pub fn new(value: T) -> Self {
        Shared(Arc::new(value))
    }
}

impl<T> Deref for Shared<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: PartialEq> PartialEq for Shared<T> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || *self.0 == *other.0
    }
}

impl<T: std::fmt::Debug> std::fmt::Debug for Shared<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl<T: Serialize> Serialize for Shared<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Shared<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        T::deserialize(d).map(Shared::new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clone_shares_the_value_and_serialises_as_the_value() {
        let a = Shared::new(vec![1.5, -2.0]);
        let b = a.clone();
        assert!(std::ptr::eq(&*a, &*b));
        assert_eq!(a, Shared::new(vec![1.5, -2.0]));
        assert_ne!(a, Shared::new(vec![1.5]));
        let json = serde_json::to_string(&a).unwrap();
        assert_eq!(json, serde_json::to_string(&vec![1.5, -2.0]).unwrap());
        let back: Shared<Vec<f64>> = serde_json::from_str(&json).unwrap();
        assert_eq!(*back, vec![1.5, -2.0]);
        assert_eq!(format!("{a:?}"), "[1.5, -2.0]");
    }
}
