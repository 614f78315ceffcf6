//! The memo of leg results: a map from a SHA-256 digest of everything a leg's result depends on
//! (the start set's content, the skill's file hash, the two guards, the reachability parameters,
//! the session seed and the leg kind) to the shared outcome. A [`super::Verifier`] keeps one for
//! the whole session, so sub-problems shared by several searches or tasks are computed once.

use std::collections::HashMap;
use std::sync::Arc;

use sha2::{Digest, Sha256};

use super::leg::LegOutcome;

/// A digest of a leg's inputs.
pub type CacheKey = [u8; 32];

/// Builds a [`CacheKey`] from labelled parts.
#[derive(Default, Clone)]
pub struct KeyBuilder {
    hasher: Sha256,
}

impl KeyBuilder {
    /// Adds a labelled byte string (length-prefixed, so parts cannot run together).
    pub fn part(mut self, label: &str, bytes: &[u8]) -> Self {
        self.hasher.update((label.len() as u64).to_le_bytes());
        self.hasher.update(label.as_bytes());
        self.hasher.update((bytes.len() as u64).to_le_bytes());
        self.hasher.update(bytes);
        self
    }

    /// Adds floats by their bit patterns.
    pub fn floats(self, label: &str, values: impl IntoIterator<Item = f64>) -> Self {
        let bytes: Vec<u8> = values
            .into_iter()
            .flat_map(|v| v.to_bits().to_le_bytes())
            .collect();
        self.part(label, &bytes)
    }

    /// The digest.
    pub fn finish(self) -> CacheKey {
        self.hasher.finalize().into()
    }
}

/// The first 8 bytes of a key as a `u64` (for seeds derived from a key).
pub fn key_u64(key: &CacheKey) -> u64 {
    u64::from_le_bytes(key[..8].try_into().expect("8 bytes"))
}

/// Leg outcomes by key, with hit/miss counters.
pub struct LegCache<S> {
    map: HashMap<CacheKey, Arc<LegOutcome<S>>>,
    /// Lookups answered from the cache.
    pub hits: usize,
    /// Lookups that had to compute.
    pub misses: usize,
}

impl<S> Default for LegCache<S> {
    fn default() -> Self {
        Self {
            map: HashMap::new(),
            hits: 0,
            misses: 0,
        }
    }
}

impl<S> LegCache<S> {
    /// The cached outcome, counting a hit or a miss.
    pub fn get(&mut self, key: &CacheKey) -> Option<Arc<LegOutcome<S>>> {
        let v = self.map.get(key).cloned();
        if v.is_some() {
            self.hits += 1;
        } else {
            self.misses += 1;
        }
        v
    }

    /// Whether `key` is stored (not counted as a lookup).
    pub fn contains(&self, key: &CacheKey) -> bool {
        self.map.contains_key(key)
    }

    /// Stores an outcome.
    pub fn insert(&mut self, key: CacheKey, value: Arc<LegOutcome<S>>) {
        self.map.insert(key, value);
    }

    /// Number of stored outcomes.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// Forgets everything (counters too).
    pub fn clear(&mut self) {
        self.map.clear();
        self.hits = 0;
        self.misses = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_separate_parts() {
        let a = KeyBuilder::default()
            .part("x", b"ab")
            .part("y", b"c")
            .finish();
        let b = KeyBuilder::default()
            .part("x", b"a")
            .part("y", b"bc")
            .finish();
        let c = KeyBuilder::default()
            .part("x", b"ab")
            .part("y", b"c")
            .finish();
        assert_ne!(a, b);
        assert_eq!(a, c);
        let f = KeyBuilder::default().floats("v", [0.0]).finish();
        let g = KeyBuilder::default().floats("v", [-0.0]).finish();
        assert_ne!(f, g, "bit patterns, not values");
    }
}
