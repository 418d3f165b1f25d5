//! The plan cache on disk: planned paths, motions and parking
//! configurations, each in a file named by the hash of its key, so that a
//! second `torpl run`, `plan` or `synth` on an unchanged cell plans nothing.
//!
//! - The key is everything the entry depends on (the planner's key structs
//!   in [`super::planned`]: the arm, its dynamics, the scene, every
//!   position, the held part, the node budget, the planner's version, the
//!   move and its start configuration, the criterion), serialised as JSON
//!   with every float given by its bits, so that the bytes are canonical.
//!   The file name is the BLAKE3 hash of those bytes.
//! - A file holds its key and its value, with the BLAKE3 hash of the
//!   value's bytes. A file that does not parse, holds another key or format,
//!   or whose value does not match its hash or does not fit the arm is
//!   ignored with a warning ([`Problem`], W0020) and the entry is planned
//!   afresh (and written again): the cache is never trusted.
//! - Files are written whole to a temporary file in the same directory and
//!   renamed into place, which is atomic: concurrent torpl processes that
//!   share the directory see a whole file or none. Two processes that plan
//!   the same entry write the same bytes.
//!
//! The directory is chosen by the driver (`TORPL_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/torpl`, else `~/.cache/torpl`); entries live in its
//! `plans/` subdirectory. Deleting the directory at any time is safe.

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The version of the file format (part of every key).
pub const FORMAT: u32 = 1;

/// Something the cache could not use, reported as a warning: a file it
/// ignored (W0020), or a directory it could not write (W0021).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    Ignored { path: PathBuf, why: String },
    Unwritable { path: PathBuf, why: String },
}

/// The plan cache in one directory.
#[derive(Debug)]
pub struct PlanCache {
    dir: PathBuf,
    problems: Mutex<Vec<Problem>>,
    /// An unwritable directory is reported once.
    unwritable: AtomicBool,
    /// Entries read from disk and written to it in this process.
    hits: AtomicU64,
    writes: AtomicU64,
}

/// A file of the cache.
#[derive(Serialize, serde::Deserialize)]
struct File<K, V> {
    torpl_plan_cache: u32,
    key: K,
    /// The BLAKE3 hash of the value's JSON bytes, in hex.
    check: String,
    value: V,
}

impl PlanCache {
    /// The cache in `dir` (created when the first entry is written).
    pub fn new(dir: impl Into<PathBuf>) -> PlanCache {
        PlanCache {
            dir: dir.into(),
            problems: Mutex::new(Vec::new()),
            unwritable: AtomicBool::new(false),
            hits: AtomicU64::new(0),
            writes: AtomicU64::new(0),
        }
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file of `key`, and the key's canonical JSON.
    fn file_of(&self, key: &impl Serialize) -> Option<(PathBuf, serde_json::Value)> {
        // Key structs of integers, strings and booleans always serialise.
        let bytes = serde_json::to_vec(key).ok()?;
        let value = serde_json::to_value(key).ok()?;
        let name = format!("{}.json", blake3::hash(&bytes).to_hex());
        Some((self.dir.join("plans").join(name), value))
    }

    /// The value stored under `key`, if a whole, matching file holds one
    /// that `valid` accepts; a file that is there but unusable is reported.
    pub fn load<V: DeserializeOwned + Serialize>(
        &self,
        key: &impl Serialize,
        valid: impl FnOnce(&V) -> bool,
    ) -> Option<V> {
        let (path, key) = self.file_of(key)?;
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
            Err(e) => {
                self.ignored(&path, format!("it cannot be read: {e}"));
                return None;
            }
        };
        let file: File<serde_json::Value, serde_json::Value> = match serde_json::from_slice(&bytes)
        {
            Ok(f) => f,
            Err(e) => {
                self.ignored(&path, format!("it is not a plan cache file: {e}"));
                return None;
            }
        };
        if file.torpl_plan_cache != FORMAT || file.key != key {
            self.ignored(
                &path,
                "it holds another entry than its name says (another format or key)".into(),
            );
            return None;
        }
        let value_bytes = serde_json::to_vec(&file.value).unwrap_or_default();
        if blake3::hash(&value_bytes).to_hex().as_str() != file.check {
            self.ignored(&path, "its content does not match its checksum".into());
            return None;
        }
        match serde_json::from_value::<V>(file.value) {
            Ok(v) if valid(&v) => {
                self.hits.fetch_add(1, Ordering::Relaxed);
                Some(v)
            }
            _ => {
                self.ignored(&path, "its plan does not fit the cell".into());
                None
            }
        }
    }

    /// Stores `value` under `key`: written to a temporary file, then renamed
    /// into place.
    pub fn store<V: Serialize>(&self, key: &impl Serialize, value: &V) {
        let Some((path, key)) = self.file_of(key) else {
            return;
        };
        // Plain data (numbers, strings, lists) always serialises.
        let value = serde_json::to_value(value).unwrap_or_default();
        let check = blake3::hash(&serde_json::to_vec(&value).unwrap_or_default())
            .to_hex()
            .to_string();
        let file = File {
            torpl_plan_cache: FORMAT,
            key,
            check,
            value,
        };
        let bytes = serde_json::to_vec(&file).unwrap_or_default();
        if let Err(e) = write_atomically(&path, &bytes) {
            if !self.unwritable.swap(true, Ordering::Relaxed) {
                lock(&self.problems).push(Problem::Unwritable {
                    path: self.dir.clone(),
                    why: e.to_string(),
                });
            }
            return;
        }
        self.writes.fetch_add(1, Ordering::Relaxed);
    }

    fn ignored(&self, path: &Path, why: String) {
        lock(&self.problems).push(Problem::Ignored {
            path: path.to_path_buf(),
            why,
        });
    }

    /// The problems met so far, each once; they are forgotten.
    pub fn take_problems(&self) -> Vec<Problem> {
        let mut v = std::mem::take(&mut *lock(&self.problems));
        v.dedup();
        v
    }

    /// Entries read from the cache so far.
    pub fn hits(&self) -> u64 {
        self.hits.load(Ordering::Relaxed)
    }

    /// Entries written so far.
    pub fn writes(&self) -> u64 {
        self.writes.load(Ordering::Relaxed)
    }
}

/// Writes `bytes` to `path` through a temporary file in its directory and a
/// rename, so that no reader sees a partial file.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let temp = dir.join(format!(
        ".tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}

/// A poisoned lock only means another thread panicked; the list is whole.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The BLAKE3 hash of `bytes`, in hex.
pub fn hash_hex(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// A float by its bits, for canonical keys.
pub fn bits(x: f64) -> u64 {
    x.to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("torpl-cache-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_stored_value_loads_back_and_a_damaged_file_is_reported_not_used() {
        let dir = scratch("roundtrip");
        let cache = PlanCache::new(&dir);
        let key = ("path", 3u32, bits(0.1));
        let value = vec![0.1f64, 1.0 / 3.0, f64::MIN_POSITIVE, -2.5e-300];
        assert_eq!(cache.load::<Vec<f64>>(&key, |_| true), None);
        cache.store(&key, &value);
        let back: Vec<f64> = cache.load(&key, |_| true).unwrap();
        // Bit for bit.
        assert_eq!(
            back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            value.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert!(cache.take_problems().is_empty());
        // Another key misses.
        assert_eq!(
            cache.load::<Vec<f64>>(&("path", 4u32, bits(0.1)), |_| true),
            None
        );
        let (path, _) = cache.file_of(&key).unwrap();
        // Truncated, edited, or another key's file: each is reported.
        let whole = std::fs::read_to_string(&path).unwrap();
        let edited = whole.replace("0.1,", "0.2,");
        assert_ne!(edited, whole);
        let (other, _) = cache.file_of(&("path", 4u32, bits(0.1))).unwrap();
        let foreign = {
            cache.store(&("path", 4u32, bits(0.1)), &value);
            std::fs::read_to_string(&other).unwrap()
        };
        for bad in [
            &whole[..whole.len() / 2],
            edited.as_str(),
            foreign.as_str(),
            "",
        ] {
            std::fs::write(&path, bad).unwrap();
            assert_eq!(cache.load::<Vec<f64>>(&key, |_| true), None, "{bad}");
            assert!(
                matches!(&cache.take_problems()[..], [Problem::Ignored { .. }]),
                "{bad}"
            );
        }
        // A value the caller finds unfit is reported too.
        cache.store(&key, &value);
        assert_eq!(cache.load::<Vec<f64>>(&key, |v| v.len() == 9), None);
        assert_eq!(cache.take_problems().len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_unwritable_directory_is_reported_once() {
        let dir = scratch("unwritable");
        // A file where the directory should be.
        std::fs::write(&dir, "").unwrap();
        let cache = PlanCache::new(&dir);
        cache.store(&1u8, &2u8);
        cache.store(&3u8, &4u8);
        assert!(matches!(
            &cache.take_problems()[..],
            [Problem::Unwritable { .. }]
        ));
        assert_eq!(cache.writes(), 0);
        let _ = std::fs::remove_file(&dir);
    }
}
