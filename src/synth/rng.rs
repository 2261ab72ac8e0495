//! Deterministic randomness: a small seeded generator for scene set-up, and stateless
//! hashes for per-pixel texture and per-frame noise, so that any frame can be rendered on
//! its own (random access) and the same seed always gives the same bytes.

/// SplitMix64: tiny, fast, and good enough for choosing positions, speeds and clothes.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// A generator for one purpose (`stream`) derived from a seed, so adding a draw in one
    /// part of a scene does not shift every other random choice.
    pub fn derive(seed: u64, stream: u64) -> Self {
        Rng::new(hash2(seed, stream))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in [lo, hi] (inclusive).
    pub fn int(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as i64
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// -1 or +1.
    pub fn sign(&mut self) -> f32 {
        if self.next_u64() & 1 == 0 { -1.0 } else { 1.0 }
    }

    /// Uniform within one of `ranges`, chosen with equal chance.
    pub fn range_of(&mut self, ranges: &[(f32, f32)]) -> f32 {
        let (lo, hi) = self.pick(ranges);
        self.range(lo, hi)
    }

    /// One of `items`.
    pub fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next_u64() % items.len() as u64) as usize]
    }
}

/// The SplitMix64 finaliser.
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

pub fn hash2(a: u64, b: u64) -> u64 {
    mix(a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ mix(b.wrapping_add(0x632B_E59B_D9B4_E019)))
}

/// A hash of a lattice point to [0, 1).
fn lattice(seed: u64, x: i32, y: i32) -> f32 {
    let h = hash2(seed, ((x as u32 as u64) << 32) | y as u32 as u64);
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// White noise in [0, 1) at integer pixel coordinates.
pub fn white(seed: u64, x: i32, y: i32) -> f32 {
    lattice(seed ^ 0x5bd1_e995, x, y)
}

/// Smooth value noise in [0, 1): bilinear with a smoothstep between lattice points one
/// unit apart.
pub fn value_noise(seed: u64, x: f32, y: f32) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i32, fy as i32);
    let (tx, ty) = (smooth(x - fx), smooth(y - fy));
    let a = lattice(seed, ix, iy);
    let b = lattice(seed, ix + 1, iy);
    let c = lattice(seed, ix, iy + 1);
    let d = lattice(seed, ix + 1, iy + 1);
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    top + (bottom - top) * ty
}

/// Side of the lattice [`tiled_noise`] repeats over.
const TILE: usize = 64;

fn tile() -> &'static [f32] {
    static TILE_VALUES: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    TILE_VALUES.get_or_init(|| {
        (0..TILE * TILE)
            .map(|i| lattice(0x7469_6c65, (i % TILE) as i32, (i / TILE) as i32))
            .collect()
    })
}

/// Smooth value noise in [0, 1) like [`value_noise`], but from a fixed 64x64 lattice
/// (offset by `seed`) instead of hashing: it repeats every 64 units, which nobody sees on
/// a coat, and costs a few table reads per pixel of every moving object.
pub fn tiled_noise(seed: u64, x: f32, y: f32) -> f32 {
    let t = tile();
    let (fx, fy) = (x.floor(), y.floor());
    let (tx, ty) = (smooth(x - fx), smooth(y - fy));
    let m = TILE as i64 - 1;
    let ix = (fx as i64 + (seed & 63) as i64) & m;
    let iy = (fy as i64 + ((seed >> 6) & 63) as i64) & m;
    let (ix1, iy1) = ((ix + 1) & m, (iy + 1) & m);
    let at = |x: i64, y: i64| t[(y as usize) * TILE + x as usize];
    let top = at(ix, iy) + (at(ix1, iy) - at(ix, iy)) * tx;
    let bottom = at(ix, iy1) + (at(ix1, iy1) - at(ix, iy1)) * tx;
    top + (bottom - top) * ty
}

/// Fractal noise in roughly [-1, 1]: `octaves` octaves of value noise, the first with
/// lattice spacing `scale` pixels.
pub fn fbm(seed: u64, x: f32, y: f32, scale: f32, octaves: u32) -> f32 {
    let (mut sum, mut amp, mut norm, mut freq) = (0.0, 1.0, 0.0, 1.0 / scale.max(1e-3));
    for o in 0..octaves {
        sum += amp * (value_noise(seed.wrapping_add(o as u64), x * freq, y * freq) * 2.0 - 1.0);
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_draws() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut c = Rng::new(8);
        let xs: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn draws_stay_in_range() {
        let mut r = Rng::new(1);
        for _ in 0..10_000 {
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
            let i = r.int(-2, 3);
            assert!((-2..=3).contains(&i));
            let n = fbm(3, r.range(-50.0, 50.0), r.range(-50.0, 50.0), 8.0, 3);
            assert!((-1.0..=1.0).contains(&n), "{n}");
        }
    }

    #[test]
    fn tiled_noise_is_continuous_and_repeats() {
        let a = tiled_noise(9, 3.999, 2.5);
        let b = tiled_noise(9, 4.001, 2.5);
        assert!((a - b).abs() < 0.01);
        assert_eq!(tiled_noise(9, 1.25, 7.5), tiled_noise(9, 65.25, 7.5));
        assert_ne!(tiled_noise(9, 1.25, 7.5), tiled_noise(10, 1.25, 7.5));
    }

    #[test]
    fn value_noise_is_continuous() {
        let a = value_noise(5, 3.999, 2.5);
        let b = value_noise(5, 4.001, 2.5);
        assert!((a - b).abs() < 0.01);
    }
}
