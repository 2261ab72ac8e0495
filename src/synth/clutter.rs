//! Things that move but are not targets: a tree crown whose leaf clumps sway in the wind,
//! and a lamp that flickers. They are what a naive motion detector trips over.

use super::rng::{self, Rng};

/// One clump of leaves.
#[derive(Debug, Clone, PartialEq)]
struct Clump {
    x: f32,
    y: f32,
    rx: f32,
    ry: f32,
    grey: f32,
    phase: f32,
    /// Sway amplitude in pixels (the crown's top sways more than its base).
    amp: f32,
}

/// A tree crown: clumps around a centre, drawn every frame at their swayed positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Crown {
    clumps: Vec<Clump>,
    seed: u64,
    /// Sway frequency in radians per second.
    omega: f32,
}

impl Crown {
    /// A crown centred on (`cx`, `cy`) with radius `r` pixels.
    pub fn new(rng: &mut Rng, cx: f32, cy: f32, r: f32) -> Self {
        let n = 240;
        let clumps = (0..n)
            .map(|_| {
                let a = rng.range(0.0, std::f32::consts::TAU);
                let d = r * rng.unit().sqrt();
                let (x, y) = (cx + d * a.cos() * 1.1, cy + d * a.sin() * 0.85);
                let size = r * rng.range(0.07, 0.16);
                Clump {
                    x,
                    y,
                    rx: size,
                    ry: size * rng.range(0.6, 0.9),
                    // Lit from above and one side; the inside of the crown is in shade.
                    grey: rng.range(40.0, 90.0)
                        + 30.0 * ((cy - y) / r).max(0.0)
                        + 15.0 * ((cx - x) / r).max(0.0)
                        - 15.0 * (1.0 - d / r),
                    phase: rng.range(0.0, std::f32::consts::TAU),
                    amp: (r * 0.04).max(0.6) * (1.3 - (y - cy) / r).clamp(0.3, 2.0),
                }
            })
            .collect();
        Crown {
            clumps,
            seed: rng.next_u64(),
            omega: rng.range(1.5, 3.5),
        }
    }

    /// Draws the crown at time `t` seconds into `buf` (`w` x `h`, packed).
    pub fn draw(&self, t: f32, buf: &mut [u8], w: usize, h: usize) {
        // Gusts: a slow envelope over the steady sway.
        let gust = 0.6 + 0.6 * (rng::value_noise(self.seed, t * 0.4, 0.0) * 2.0 - 1.0).abs();
        for (i, c) in self.clumps.iter().enumerate() {
            let s = (self.omega * t + c.phase).sin() * 0.7
                + (2.3 * self.omega * t + 1.7 * c.phase).sin() * 0.3;
            let dx = c.amp * gust * s;
            let dy = 0.3 * c.amp * gust * (self.omega * t * 1.3 + c.phase).cos();
            let (cx, cy) = (c.x + dx, c.y + dy);
            let (x0, x1) = (clampi(cx - c.rx, w), clampi(cx + c.rx + 1.0, w));
            let (y0, y1) = (clampi(cy - c.ry, h), clampi(cy + c.ry + 1.0, h));
            let leaf_seed = self.seed ^ (i as u64) << 8;
            for y in y0..y1 {
                for x in x0..x1 {
                    let ex = (x as f32 + 0.5 - cx) / c.rx;
                    let ey = (y as f32 + 0.5 - cy) / c.ry;
                    if ex * ex + ey * ey <= 1.0 {
                        // Leaves in the clump's own frame, so they move with it; a few
                        // gaps let the background through near the clump's rim.
                        let lx = (x as f32 - dx).round() as i32;
                        let ly = (y as f32 - dy).round() as i32;
                        let n = rng::white(leaf_seed, lx, ly);
                        if n < 0.25 * (ex * ex + ey * ey) {
                            continue;
                        }
                        let leaf = n * 44.0 - 22.0;
                        let lit = -10.0 * ey;
                        buf[y * w + x] = (c.grey + leaf + lit).clamp(0.0, 255.0) as u8;
                    }
                }
            }
        }
    }
}

fn clampi(v: f32, max: usize) -> usize {
    (v.floor().max(0.0) as usize).min(max)
}

/// A flickering light: a bright core and a glow on the surfaces around it.
#[derive(Debug, Clone, PartialEq)]
pub struct Flicker {
    pub x: f32,
    pub y: f32,
    /// Glow radius in pixels.
    pub radius: f32,
    /// Grey levels added at full brightness at the centre.
    pub strength: f32,
    pub seed: u64,
}

impl Flicker {
    /// Brightness in [0, 1] at frame `index`, rendered at `fps`: mostly steady, with
    /// bursts of rapid flicker like a failing fluorescent tube.
    pub fn level(&self, t: f32) -> f32 {
        let slot = (t * 2.0).floor() as u64;
        let burst = rng::hash2(self.seed, slot) % 3 == 0;
        if !burst {
            return 0.9 + 0.1 * (t * 50.0).sin().abs();
        }
        let fast = (t * 30.0).floor() as u64;
        ((rng::hash2(self.seed ^ 1, fast) >> 40) as f32 / (1u64 << 24) as f32).powf(0.7)
    }

    pub fn draw(&self, t: f32, buf: &mut [u8], w: usize, h: usize) {
        let level = self.level(t);
        let r = self.radius;
        let (x0, x1) = (
            clampi(self.x - 3.0 * r, w),
            clampi(self.x + 3.0 * r + 1.0, w),
        );
        let (y0, y1) = (
            clampi(self.y - 3.0 * r, h),
            clampi(self.y + 3.0 * r + 1.0, h),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                let dx = (x as f32 + 0.5 - self.x) / r;
                let dy = (y as f32 + 0.5 - self.y) / r;
                let d2 = dx * dx + dy * dy;
                let add = if d2 < 0.12 {
                    255.0
                } else {
                    level * self.strength * (-d2 * 0.5).exp()
                };
                let p = &mut buf[y * w + x];
                *p = (*p as f32 + add * if d2 < 0.12 { level } else { 1.0 }).min(255.0) as u8;
            }
        }
    }
}
