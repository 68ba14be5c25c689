//! Read-only data that several instances in one process build alike (the coupling tables, the
//! plate's surface tables): built once and shared by every live holder of the same key. An FMU
//! loaded once serves many instances (a master that runs one experiment after another keeps the
//! library and frees the previous instance only after it has made the next), and each would
//! otherwise read or build its own copy: tens of MB and up to tens of milliseconds each time.
//!
//! Only weak references are kept: when the last holder goes, so do the data.
//!
//! Also the file format of everything kept on disk (the coupling tables, the plate models):
//! framed, checksummed and written atomically, so that a truncated, corrupt, concurrent or
//! foreign file is never read as valid.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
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

/// Checksum of a file's payload: FNV-1a's step on 64-bit little-endian words in four
/// interleaved lanes, then the lanes and the tail bytes folded in by byte-wise FNV-1a. Each
/// step is a bijection of the lane's state, so any change of one word is detected; it runs at
/// memory speed, where byte-wise FNV-1a took 47 ms for the 34 MB tables (a third of their
/// load). Not cryptographic.
pub fn checksum64(bytes: &[u8]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut lanes = [0xcbf2_9ce4_8422_2325u64; 4];
    let chunks = bytes.chunks_exact(32);
    let tail = chunks.remainder();
    for c in chunks {
        for (k, lane) in lanes.iter_mut().enumerate() {
            let mut w = [0u8; 8];
            w.copy_from_slice(&c[8 * k..8 * k + 8]);
            *lane = (*lane ^ u64::from_le_bytes(w)).wrapping_mul(PRIME);
        }
    }
    let mut fold = Vec::with_capacity(32 + tail.len() + 8);
    for lane in lanes {
        fold.extend_from_slice(&lane.to_le_bytes());
    }
    fold.extend_from_slice(tail);
    fold.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    fnv1a64(&fold)
}

/// A framed file: magic, key, payload length, payload, [`checksum64`] of the payload.
pub fn frame(magic: &[u8; 8], key: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + 32);
    out.extend_from_slice(magic);
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&checksum64(payload).to_le_bytes());
    out
}

/// The payload of a framed file; Err (with the reason, naming `what`) on a wrong magic, key,
/// length or checksum.
pub fn unframe<'a>(
    bytes: &'a [u8],
    magic: &[u8; 8],
    expected_key: u64,
    what: &str,
) -> Result<&'a [u8], String> {
    let u64_at = |o: usize| -> Result<u64, String> {
        bytes
            .get(o..o + 8)
            .and_then(|s| s.try_into().ok())
            .map(u64::from_le_bytes)
            .ok_or_else(|| format!("{what}: truncated at byte {o} of {}", bytes.len()))
    };
    if bytes.get(..8) != Some(magic.as_slice()) {
        return Err(format!("{what}: bad magic"));
    }
    let key = u64_at(8)?;
    if key != expected_key {
        return Err(format!(
            "{what} key: expected {expected_key:016x}, got {key:016x}"
        ));
    }
    let len = u64_at(16)? as usize;
    if bytes.len() != 24usize.saturating_add(len).saturating_add(8) {
        return Err(format!(
            "{what} length: expected {} bytes, got {}",
            24usize.saturating_add(len).saturating_add(8),
            bytes.len()
        ));
    }
    let payload = &bytes[24..24 + len];
    if u64_at(24 + len)? != checksum64(payload) {
        return Err(format!("{what}: checksum mismatch"));
    }
    Ok(payload)
}

/// Writes atomically: a unique temporary file in `dir`, synced, then renamed over `path`
/// (a reader sees the old file, the new one, or none, never a partial file).
pub fn save_atomic(dir: &Path, path: &Path, bytes: &[u8], what: &str) -> Result<(), String> {
    use std::io::Write;
    std::fs::create_dir_all(dir).map_err(|e| format!("{what} dir {dir:?}: {e}"))?;
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(
        ".{name}.{}.{}.{}.tmp",
        std::process::id(),
        nanos,
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("{what} write {path:?}: {e}"));
    }
    Ok(())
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
    fn the_checksum_sees_every_flipped_bit_and_every_length() {
        let data: Vec<u8> = (0..1000u32)
            .map(|k| (k.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        let c = checksum64(&data);
        for i in 0..data.len() {
            for bit in 0..8 {
                let mut d = data.clone();
                d[i] ^= 1 << bit;
                assert_ne!(checksum64(&d), c, "byte {i} bit {bit}");
            }
        }
        for n in 0..data.len() {
            assert_ne!(checksum64(&data[..n]), c, "length {n}");
        }
        // trailing zeros are not the same payload either
        let mut z = data.clone();
        z.push(0);
        assert_ne!(checksum64(&z), c);
    }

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
