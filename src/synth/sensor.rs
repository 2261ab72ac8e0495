//! The camera's sensor and encoder: global illumination (gain), shot and read noise, and
//! JPEG-like 8x8 blockiness. Noise is drawn from a generator seeded by the frame number,
//! so every frame renders the same on its own.

use super::rng;

/// How the scene's light changes over time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lighting {
    Constant(f32),
    /// A slow change from `from` to `to` gain between `t0` and `t1` seconds (clouds, dusk).
    Drift {
        from: f32,
        to: f32,
        t0: f32,
        t1: f32,
    },
    /// The gain jumps from `from` to `to` at `at` seconds (lights switched on).
    Switch {
        from: f32,
        to: f32,
        at: f32,
    },
}

impl Lighting {
    pub fn gain(&self, t: f32) -> f32 {
        match *self {
            Lighting::Constant(g) => g,
            Lighting::Drift { from, to, t0, t1 } => {
                let u = ((t - t0) / (t1 - t0).max(1e-3)).clamp(0.0, 1.0);
                from + (to - from) * u * u * (3.0 - 2.0 * u)
            }
            Lighting::Switch { from, to, at } => {
                if t < at {
                    from
                } else {
                    to
                }
            }
        }
    }
}

/// Noise and compression settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Noise strength: 1 is a decent CCTV camera in daylight (sigma about 2 grey levels).
    pub noise: f32,
    /// Quantiser step of the 8x8 block residual, or `None` for no blockiness.
    pub block_step: Option<f32>,
}

/// Output grey of scene black and of scene white at gain 1.
const BLACK: f32 = 12.0;
const WHITE: f32 = 240.0;

/// Gaussian samples (times 64) indexed by 10 random bits.
const TABLE_BITS: u32 = 10;

pub struct SensorState {
    gauss: Vec<i32>,
    /// Per input grey: the output grey and its noise sigma, both times 256.
    level_q8: [i32; 256],
    sigma_q2: [i32; 256],
}

impl SensorState {
    pub fn new() -> Self {
        // Inverse-CDF samples at evenly spaced quantiles: an exact, deterministic table.
        let n = 1usize << TABLE_BITS;
        let gauss = (0..n)
            .map(|i| (inv_normal((i as f64 + 0.5) / n as f64) * 64.0).round() as i32)
            .collect();
        SensorState {
            gauss,
            level_q8: [0; 256],
            sigma_q2: [0; 256],
        }
    }

    /// Turns the scene radiance `src` (packed, `w` x `h`) into frame `out` (rows `stride`
    /// apart) under gain `gain`, with the noise of frame `frame_seed`.
    #[allow(clippy::too_many_arguments)]
    pub fn expose(
        &mut self,
        sensor: &Sensor,
        gain: f32,
        frame_seed: u64,
        src: &[u8],
        w: usize,
        h: usize,
        out: &mut [u8],
        stride: usize,
    ) {
        for v in 0..256 {
            // CCTV cameras lift the black level and keep highlights short of full scale.
            let level = (BLACK + v as f32 * gain * (WHITE - BLACK) / 255.0).min(255.0);
            self.level_q8[v] = (level * 256.0) as i32;
            let sigma = sensor.noise * (1.5 + 0.03 * level).sqrt();
            self.sigma_q2[v] = (sigma * 4.0) as i32;
        }
        let mask = (1u64 << TABLE_BITS) - 1;
        for y in 0..h {
            let mut state = rng::hash2(frame_seed, y as u64) | 1;
            let row = &src[y * w..(y + 1) * w];
            let dst = &mut out[y * stride..y * stride + w];
            let mut bits = 0u64;
            let mut left = 0;
            for (d, &s) in dst.iter_mut().zip(row) {
                if left == 0 {
                    // xorshift64*: six samples of ten bits per step.
                    state ^= state >> 12;
                    state ^= state << 25;
                    state ^= state >> 27;
                    bits = state.wrapping_mul(0x2545_F491_4F6C_DD1D);
                    left = 6;
                }
                let g = self.gauss[(bits & mask) as usize];
                bits >>= TABLE_BITS;
                left -= 1;
                let v = self.level_q8[s as usize] + g * self.sigma_q2[s as usize];
                *d = ((v + 128) >> 8).clamp(0, 255) as u8;
            }
        }
        if let Some(step) = sensor.block_step {
            blockify(out, w, h, stride, step);
        }
    }
}

impl Default for SensorState {
    fn default() -> Self {
        Self::new()
    }
}

/// JPEG-like loss: in each 8x8 block the mean is kept (coarsely) and the detail around it
/// quantised, which flattens noise and leaves steps at block edges. Integer arithmetic:
/// this runs over every pixel of every frame.
fn blockify(out: &mut [u8], w: usize, h: usize, stride: usize, step: f32) {
    let step = (step.round() as i32).max(1);
    // The quantised residual for every residual -255..=255: a table read, not a division.
    let mut quant = [0i16; 511];
    for (i, q) in quant.iter_mut().enumerate() {
        *q = ((i as i32 - 255 + step / 2).div_euclid(step) * step) as i16;
    }
    for by in (0..h).step_by(8) {
        for bx in (0..w).step_by(8) {
            let (bw, bh) = ((w - bx).min(8), (h - by).min(8));
            let n = (bw * bh) as i32;
            let mut sum = 0i32;
            for y in by..by + bh {
                for &v in &out[y * stride + bx..y * stride + bx + bw] {
                    sum += v as i32;
                }
            }
            let mean = (sum + n / 2) / n;
            let dc = (mean + 1) / 3 * 3;
            for y in by..by + bh {
                for v in &mut out[y * stride + bx..y * stride + bx + bw] {
                    let r = quant[(*v as i32 - mean + 255) as usize] as i32;
                    *v = (dc + r).clamp(0, 255) as u8;
                }
            }
        }
    }
}

/// The inverse of the standard normal CDF (Acklam's rational approximation; the
/// coefficients are quoted as published).
#[allow(clippy::excessive_precision)]
fn inv_normal(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_stated_spread() {
        let mut s = SensorState::new();
        let src = vec![100u8; 64 * 64];
        let mut out = vec![0u8; 64 * 64];
        let sensor = Sensor {
            noise: 1.0,
            block_step: None,
        };
        s.expose(&sensor, 1.0, 42, &src, 64, 64, &mut out, 64);
        let n = out.len() as f64;
        let mean = out.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = out.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
        let level = (BLACK + 100.0 * (WHITE - BLACK) / 255.0) as f64;
        let want = (1.5 + 0.03 * level).sqrt();
        assert!((mean - level).abs() < 0.2, "{mean} vs {level}");
        assert!((var.sqrt() - want).abs() < 0.3, "{} vs {want}", var.sqrt());
    }

    #[test]
    fn gain_and_switch() {
        let l = Lighting::Switch {
            from: 0.5,
            to: 1.0,
            at: 2.0,
        };
        assert_eq!(l.gain(1.99), 0.5);
        assert_eq!(l.gain(2.0), 1.0);
        let d = Lighting::Drift {
            from: 1.0,
            to: 0.5,
            t0: 0.0,
            t1: 10.0,
        };
        assert!((d.gain(5.0) - 0.75).abs() < 1e-6);
    }

    #[test]
    fn blocks_keep_their_mean_and_quantise_detail() {
        let mut img: Vec<u8> = (0..16 * 8).map(|i| (i * 7 % 200) as u8).collect();
        let block_mean = |img: &[u8], bx: usize| {
            (0..8)
                .flat_map(|y| img[y * 16 + bx..y * 16 + bx + 8].to_vec())
                .map(|v| v as f32)
                .sum::<f32>()
                / 64.0
        };
        let before = [block_mean(&img, 0), block_mean(&img, 8)];
        blockify(&mut img, 16, 8, 16, 8.0);
        for (k, bx) in [0, 8].into_iter().enumerate() {
            assert!((block_mean(&img, bx) - before[k]).abs() <= 2.0);
            let mut levels: Vec<u8> = (0..8)
                .flat_map(|y| img[y * 16 + bx..y * 16 + bx + 8].to_vec())
                .collect();
            levels.sort_unstable();
            levels.dedup();
            assert!(levels.len() <= 200 / 8 + 2, "{} levels", levels.len());
        }
    }
}
