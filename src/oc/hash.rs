//! Stable hashes of keys and bytes (identical on every platform, thread count and version), used
//! for output names, shard assignment and derived seeds.

/// One SplitMix64 step (Steele, Lea, Flood 2014): the finaliser applied to `x + golden gamma`.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 64-bit FNV-1a of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// A fast 64-bit hash of a byte stream fed in pieces (eight bytes per multiply, then a SplitMix64
/// finaliser); not cryptographic: it detects changed content, it does not resist forgery.
#[derive(Clone, Debug)]
pub struct ContentHasher {
    h: u64,
    len: u64,
    tail: [u8; 8],
    n_tail: usize,
}

impl Default for ContentHasher {
    fn default() -> Self {
        ContentHasher { h: 0x243F_6A88_85A3_08D3, len: 0, tail: [0; 8], n_tail: 0 }
    }
}

impl ContentHasher {
    fn word(&mut self, w: u64) {
        self.h = (self.h.rotate_left(23) ^ w).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }

    /// Feeds bytes.
    pub fn update(&mut self, mut bytes: &[u8]) {
        self.len += bytes.len() as u64;
        if self.n_tail > 0 {
            let take = (8 - self.n_tail).min(bytes.len());
            self.tail[self.n_tail..self.n_tail + take].copy_from_slice(&bytes[..take]);
            self.n_tail += take;
            bytes = &bytes[take..];
            if self.n_tail < 8 {
                return;
            }
            self.word(u64::from_le_bytes(self.tail));
            self.n_tail = 0;
        }
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.word(u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]));
        }
        let r = chunks.remainder();
        self.tail[..r.len()].copy_from_slice(r);
        self.n_tail = r.len();
    }

    /// The hash of everything fed (the length is part of it).
    pub fn finish(&self) -> u64 {
        let mut h = self.clone();
        if h.n_tail > 0 {
            let mut last = [0u8; 8];
            last[..h.n_tail].copy_from_slice(&h.tail[..h.n_tail]);
            h.word(u64::from_le_bytes(last));
        }
        let mut z = h.h ^ h.len.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// [`ContentHasher`] over one slice.
pub fn content_hash(bytes: &[u8]) -> u64 {
    let mut h = ContentHasher::default();
    h.update(bytes);
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_the_published_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn content_hash_does_not_depend_on_how_the_bytes_are_fed_and_sees_every_byte() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let whole = content_hash(&data);
        for cut in [0, 1, 3, 7, 8, 9, 500, 999, 1000] {
            let mut h = ContentHasher::default();
            h.update(&data[..cut]);
            h.update(&data[cut..]);
            assert_eq!(h.finish(), whole, "cut {cut}");
        }
        let mut seen = std::collections::HashSet::new();
        assert!(seen.insert(whole));
        for i in 0..data.len() {
            let mut d = data.clone();
            d[i] ^= 1;
            assert!(seen.insert(content_hash(&d)), "flipping byte {i} collided");
        }
        assert_ne!(content_hash(&data[..999]), content_hash(&[&data[..999], &[0u8][..]].concat()), "length counts");
    }
}
