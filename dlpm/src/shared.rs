//! Read-only data that several instances in one process build alike (the coupling tables, the
//! plate's surface tables): built once and shared by every live holder of the same key. An FMU
//! loaded once serves many instances (a master that runs one experiment after another keeps the
//! library and frees the previous instance only after it has made the next), and each would
//! otherwise read or build its own copy: tens of MB and up to tens of milliseconds each time.
//!
//! Only weak references are kept: when the last holder goes, so do the data.

use std::sync::{Arc, Mutex, Weak};

/// FNV-1a, 64 bit: keys of what data depend on, and checksums (not cryptographic; it detects
/// truncation and corruption, and distinguishes configurations).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A process-wide set of shared values by key.
pub struct Shared<T> {
    live: Mutex<Vec<(u64, Weak<T>)>>,
}

impl<T> Shared<T> {
    pub const fn new() -> Self {
        Shared {
            live: Mutex::new(Vec::new()),
        }
    }

    /// The live value of `key`, else the one `build` makes (outside the lock: two threads that
    /// miss together both build, and the later one is kept; the values are equal).
    pub fn get_or_try_build(
        &self,
        key: u64,
        build: impl FnOnce() -> Result<T, String>,
    ) -> Result<Arc<T>, String> {
        let find = || -> Option<Arc<T>> {
            let live = self.live.lock().unwrap_or_else(|e| e.into_inner());
            live.iter()
                .find(|(k, _)| *k == key)
                .and_then(|(_, w)| w.upgrade())
        };
        if let Some(v) = find() {
            return Ok(v);
        }
        let v = Arc::new(build()?);
        let mut live = self.live.lock().unwrap_or_else(|e| e.into_inner());
        live.retain(|(k, w)| w.strong_count() > 0 && *k != key);
        live.push((key, Arc::downgrade(&v)));
        Ok(v)
    }
}

impl<T> Default for Shared<T> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_live_value_is_shared_and_a_dropped_one_is_built_again() {
        static S: Shared<Vec<u8>> = Shared::new();
        let builds = std::cell::Cell::new(0);
        let build = || {
            builds.set(builds.get() + 1);
            Ok(vec![1, 2, 3])
        };
        let a = S.get_or_try_build(7, build).unwrap();
        let b = S.get_or_try_build(7, build).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let c = S.get_or_try_build(8, build).unwrap();
        assert!(!Arc::ptr_eq(&a, &c));
        assert_eq!(builds.get(), 2);
        drop((a, b));
        let d = S.get_or_try_build(7, build).unwrap();
        assert_eq!(*d, vec![1, 2, 3]);
        assert_eq!(builds.get(), 3);
        assert!(S.get_or_try_build(9, || Err("no".into())).is_err());
        drop((c, d));
    }
}
