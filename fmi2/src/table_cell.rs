//! [`TableCell`]: a model table built on first use that an FMU library can free again when it
//! is unloaded.
//!
//! A `static OnceLock<ModelTable>` is never dropped: in a shared library that a master loads
//! and unloads again and again (fmpy's `simulate_fmu` does so on every call) each load builds
//! the table anew and the last one's heap blocks are lost when the library is unmapped, some
//! 40 KiB per cycle for AUVPlant. A `TableCell` registers itself on first use, and
//! [`release_tables`] (called by this layer's unload hook) frees every registered table. It
//! lives here, not in the model-description crate, because it is the FFI lifetime of a shared
//! library that needs it, and this crate holds all the unsafe code. A cell may hold more than
//! the table (a [`Declared`](crate::Declared): the table with the variables' accessors), so
//! it is generic, `ModelTable` by default.

use std::ptr::null_mut;
use std::sync::atomic::{AtomicPtr, Ordering};

use model_description::ModelTable;

/// A lazily built `&'static T` (a [`ModelTable`] unless said otherwise) that
/// [`release_tables`] can free.
// `repr(C)` with the releaser first: the registry keeps cells of every `T` as pointers to
// their releaser, which is at the cell's own address.
#[repr(C)]
pub struct TableCell<T: 'static = ModelTable> {
    release: Releaser,
    table: AtomicPtr<T>,
}

/// Frees what the cell at this address holds (the cell's `T` is known to the function only).
struct Releaser(unsafe fn(*const Releaser));

/// More cells than tables exist; a cell that finds no free slot is simply never released.
const SLOTS: usize = 16;
static REGISTERED: [AtomicPtr<Releaser>; SLOTS] = [const { AtomicPtr::new(null_mut()) }; SLOTS];

/// # Safety
/// `cell` points to a live `TableCell<T>` (the registry holds `static` cells only).
unsafe fn release_cell<T: Send + Sync + 'static>(cell: *const Releaser) {
    // SAFETY: the caller's promise; the releaser is the first field of a `repr(C)` cell, so
    // the cell and its releaser share the address.
    unsafe { (*cell.cast::<TableCell<T>>()).release() }
}

impl<T: Send + Sync + 'static> TableCell<T> {
    pub const fn new() -> TableCell<T> {
        TableCell {
            release: Releaser(release_cell::<T>),
            table: AtomicPtr::new(null_mut()),
        }
    }

    /// The table, built by `build` on first use (a racing second build is dropped).
    // Inlined: every get/set of a variable passes here (the dispatch lives in the cell), and
    // the first-use path stays out of line.
    #[inline]
    pub fn get_or_init(&'static self, build: impl FnOnce() -> T) -> &'static T {
        let p = self.table.load(Ordering::Acquire);
        if !p.is_null() {
            // SAFETY: a published pointer stays valid until release_tables, which runs only
            // when no code of this library can run any more (library unload).
            return unsafe { &*p };
        }
        self.init(build)
    }

    #[cold]
    #[inline(never)]
    fn init(&'static self, build: impl FnOnce() -> T) -> &'static T {
        let new = Box::into_raw(Box::new(build()));
        match self
            .table
            .compare_exchange(null_mut(), new, Ordering::AcqRel, Ordering::Acquire)
        {
            Ok(_) => {
                let me = (self as *const TableCell<T>).cast::<Releaser>().cast_mut();
                let _ = REGISTERED.iter().any(|slot| {
                    slot.compare_exchange(null_mut(), me, Ordering::AcqRel, Ordering::Acquire)
                        .is_ok()
                });
                // SAFETY: as above.
                unsafe { &*new }
            }
            Err(existing) => {
                // SAFETY: `new` was never published.
                drop(unsafe { Box::from_raw(new) });
                // SAFETY: as above.
                unsafe { &*existing }
            }
        }
    }

    fn release(&self) {
        let p = self.table.swap(null_mut(), Ordering::AcqRel);
        if !p.is_null() {
            // SAFETY: the pointer came from Box::into_raw in get_or_init and is unpublished now.
            drop(unsafe { Box::from_raw(p) });
        }
    }
}

impl<T: Send + Sync + 'static> Default for TableCell<T> {
    fn default() -> Self {
        TableCell::new()
    }
}

/// Frees every table built so far; a later `get_or_init` builds it again.
///
/// # Safety
/// No `&'static ModelTable` handed out before may be used afterwards: call it only when no
/// code of this library runs any more and nothing keeps a table (a library's unload hook with
/// no instance alive).
pub unsafe fn release_tables() {
    for slot in &REGISTERED {
        let cell = slot.swap(null_mut(), Ordering::AcqRel);
        if !cell.is_null() {
            // SAFETY: a registered cell is a `static TableCell` (get_or_init takes
            // `&'static self`), so the pointer is valid for the program's life, and its
            // releaser is the one `new` gave it for its own `T`.
            unsafe { ((*cell).0)(cell) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // release_tables itself is exercised by the FMU load/unload test
    // (tests/python/test_hardening_memory.py): here it would free tables other tests hold.
    #[test]
    fn the_table_is_built_once() {
        static CELL: TableCell = TableCell::new();
        let mut builds = 0;
        let a = CELL.get_or_init(|| {
            builds += 1;
            model_description::sample_table()
        }) as *const ModelTable;
        let b = CELL.get_or_init(|| unreachable!()) as *const ModelTable;
        assert_eq!((a, builds), (b, 1));
    }
}
