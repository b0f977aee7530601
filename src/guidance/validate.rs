//! Checks of a restored (deserialised) path follower, kept apart from the guidance laws.

use super::{Path, PathFollower};

impl PathFollower {
    /// A restored follower must hold a path that `Path::new` accepts and an active segment
    /// inside it (an index past the end panics in the next update).
    pub fn validate(&self) -> Result<(), String> {
        Path::new(self.path.segments.to_vec()).map_err(|e| e.to_string())?;
        if self.active >= self.path.segments.len() {
            return Err(format!(
                "active segment {} of a path of {}",
                self.active,
                self.path.segments.len()
            ));
        }
        Ok(())
    }
}
