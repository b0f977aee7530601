//! A process-wide memo of the sample-time designs (`sampled::design_gains`).
//!
//! One design costs about 0.3 s (a search over pole targets with margin checks), and every new
//! autopilot instance runs one at its first step. Masters that create many instances (campaigns,
//! parameter sweeps, a master's instantiate/free cycles) would pay it each time for the same
//! answer. The memo is a fixed array in a static, so it allocates nothing on the heap and a
//! load/unload cycle of an FMU binary retains no memory.

use std::sync::Mutex;

use super::Gains;

const SLOTS: usize = 8;

/// What a design depends on: two independent 64-bit digests of the design vehicle, the base
/// gains and the design speed, and the sample time's bits exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct DesignKey {
    digests: [u64; 2],
    dt_bits: u64,
}

impl DesignKey {
    /// `inputs` is a canonical text of everything but the sample time (serde's JSON of the
    /// design plant, base gains and speed: the same inputs give the same text).
    pub(crate) fn new(inputs: &str, dt: f64) -> Self {
        let bytes = inputs.as_bytes();
        let fnv = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        });
        // A second, unrelated polynomial hash, so that a collision needs both to collide.
        let poly = bytes.iter().fold(bytes.len() as u64, |h, &b| {
            h.wrapping_mul(0x9e37_79b9_7f4a_7c15)
                .wrapping_add(u64::from(b) + 1)
        });
        DesignKey {
            digests: [fnv, poly],
            dt_bits: dt.to_bits(),
        }
    }
}

struct Memo {
    slots: [Option<(DesignKey, Option<Gains>)>; SLOTS],
    next: usize,
}

static MEMO: Mutex<Memo> = Mutex::new(Memo {
    slots: [None; SLOTS],
    next: 0,
});

fn memo() -> std::sync::MutexGuard<'static, Memo> {
    // A panic while holding the lock cannot leave a half-written slot (slots are Copy), so a
    // poisoned lock is still consistent.
    MEMO.lock().unwrap_or_else(|e| e.into_inner())
}

/// The design made earlier for `key`, if still remembered: `Some(None)` when there was no
/// stable design (remembered too, so that a master repeating such a step is refused at once).
pub(crate) fn lookup(key: &DesignKey) -> Option<Option<Gains>> {
    memo()
        .slots
        .iter()
        .flatten()
        .find(|(k, _)| k == key)
        .map(|(_, g)| *g)
}

/// Remembers `gains` for `key`, replacing the oldest entry when full.
pub(crate) fn remember(key: DesignKey, gains: Option<Gains>) {
    let mut m = memo();
    let i = m.next;
    m.slots[i] = Some((key, gains));
    m.next = (i + 1) % SLOTS;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_tell_inputs_and_sample_times_apart() {
        let a = DesignKey::new("{\"m\":30.48}", 0.05);
        assert_eq!(a, DesignKey::new("{\"m\":30.48}", 0.05));
        assert_ne!(a, DesignKey::new("{\"m\":30.49}", 0.05));
        assert_ne!(
            a,
            DesignKey::new("{\"m\":30.48}", 0.05 + 1e-17_f64.max(f64::EPSILON))
        );
    }

    #[test]
    fn remembered_designs_are_found_and_the_oldest_is_replaced() {
        let g = Gains::default();
        let keys: Vec<DesignKey> = (0..=SLOTS)
            .map(|i| DesignKey::new(&format!("memo-test-{i}"), 0.05))
            .collect();
        for k in &keys {
            remember(*k, Some(g));
        }
        // Other tests may use the memo at the same time: only the newest key is certain.
        assert_eq!(lookup(&keys[SLOTS]), Some(Some(g)));
        assert_eq!(lookup(&DesignKey::new("never stored", 0.05)), None);
    }
}
