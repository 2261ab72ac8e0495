//! The rasteriser: convex shapes filled into a sprite (an object's own small canvas with a
//! coverage mask), so the renderer knows exactly which pixels belong to which object.
//!
//! Pixels are covered when their centre lies inside a shape: a hard edge, so ground truth
//! is exact. Softness comes later, from the optics blur of the whole object.

use super::rng;

/// A point in image pixels (x right, y down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pt {
    pub x: f32,
    pub y: f32,
}

pub const fn pt(x: f32, y: f32) -> Pt {
    Pt { x, y }
}

/// A shape in image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Ellipse {
        c: Pt,
        rx: f32,
        ry: f32,
    },
    /// All points within `r` of the segment `a`-`b` (a limb).
    Capsule {
        a: Pt,
        b: Pt,
        r: f32,
    },
    /// A convex polygon of `n` (3 to 6) points, in either winding.
    Poly {
        pts: [Pt; 6],
        n: usize,
    },
}

impl Shape {
    pub fn poly(points: &[Pt]) -> Shape {
        let mut pts = [Pt::default(); 6];
        let n = points.len().min(6);
        pts[..n].copy_from_slice(&points[..n]);
        Shape::Poly { pts, n }
    }

    /// Bounding box `(x0, y0, x1, y1)`, inclusive-exclusive, in pixel indices.
    pub fn bounds(&self) -> (i32, i32, i32, i32) {
        let (lx, ly, hx, hy) = match *self {
            Shape::Ellipse { c, rx, ry } => (c.x - rx, c.y - ry, c.x + rx, c.y + ry),
            Shape::Capsule { a, b, r } => (
                a.x.min(b.x) - r,
                a.y.min(b.y) - r,
                a.x.max(b.x) + r,
                a.y.max(b.y) + r,
            ),
            Shape::Poly { pts, n } => pts[..n].iter().fold(
                (f32::MAX, f32::MAX, f32::MIN, f32::MIN),
                |(lx, ly, hx, hy), p| (lx.min(p.x), ly.min(p.y), hx.max(p.x), hy.max(p.y)),
            ),
        };
        (
            (lx - 0.5).floor() as i32,
            (ly - 0.5).floor() as i32,
            (hx + 0.5).ceil() as i32 + 1,
            (hy + 0.5).ceil() as i32 + 1,
        )
    }

    /// True when the point `p` (a pixel centre) is inside.
    pub fn contains(&self, p: Pt) -> bool {
        match *self {
            Shape::Ellipse { c, rx, ry } => {
                let dx = (p.x - c.x) / rx.max(1e-3);
                let dy = (p.y - c.y) / ry.max(1e-3);
                dx * dx + dy * dy <= 1.0
            }
            Shape::Capsule { a, b, r } => dist2_to_segment(p, a, b) <= r * r,
            Shape::Poly { pts, n } => {
                let (mut pos, mut neg) = (false, false);
                for i in 0..n {
                    let (u, v) = (pts[i], pts[(i + 1) % n]);
                    let cross = (v.x - u.x) * (p.y - u.y) - (v.y - u.y) * (p.x - u.x);
                    pos |= cross > 0.0;
                    neg |= cross < 0.0;
                }
                !(pos && neg)
            }
        }
    }
}

fn dist2_to_segment(p: Pt, a: Pt, b: Pt) -> f32 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.x - a.x) * dx + (p.y - a.y) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (p.x - (a.x + t * dx), p.y - (a.y + t * dy));
    ex * ex + ey * ey
}

/// How a shape's pixels are shaded: a base grey, a pattern that moves with the object, a
/// vertical gradient (light from above) and an optional cut (only pixels above `clip_y`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tone {
    pub base: f32,
    pub pattern: Pattern,
    /// Grey levels added per pixel going down (negative: darker toward the bottom).
    pub grad: f32,
    /// Reference row for the gradient.
    pub grad_y0: f32,
    /// Paint only pixels whose centre is above this row (hair on a head).
    pub clip_y: Option<f32>,
}

impl Tone {
    pub fn flat(base: f32) -> Self {
        Tone {
            base,
            pattern: Pattern::Plain,
            grad: 0.0,
            grad_y0: 0.0,
            clip_y: None,
        }
    }

    pub fn with_pattern(mut self, pattern: Pattern) -> Self {
        self.pattern = pattern;
        self
    }

    pub fn with_grad(mut self, grad: f32, y0: f32) -> Self {
        self.grad = grad;
        self.grad_y0 = y0;
        self
    }

    pub fn clipped_above(mut self, y: f32) -> Self {
        self.clip_y = Some(y);
        self
    }

    /// The grey at pixel centre `p`; `origin` is the object's anchor, so patterns move
    /// with the object, and `unit` its pixels per metre, so they scale with distance.
    fn shade(&self, p: Pt, origin: Pt, unit: f32) -> f32 {
        let (lx, ly) = ((p.x - origin.x) / unit, (p.y - origin.y) / unit);
        let pat = match self.pattern {
            Pattern::Plain => 0.0,
            Pattern::Stripes { period, amp } => {
                if (ly / period).rem_euclid(1.0) < 0.5 {
                    amp
                } else {
                    -amp
                }
            }
            Pattern::Checks { period, amp } => {
                let a = (lx / period).floor() as i32 + (ly / period).floor() as i32;
                if a & 1 == 0 { amp } else { -amp }
            }
            Pattern::Mottled { seed, scale, amp } => {
                amp * (rng::tiled_noise(seed, lx / scale, ly / scale) * 2.0 - 1.0)
            }
        };
        self.base + pat + self.grad * (p.y - self.grad_y0)
    }
}

/// Surface patterns, in the object's own metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pattern {
    Plain,
    /// Horizontal bands `period` metres apart.
    Stripes {
        period: f32,
        amp: f32,
    },
    Checks {
        period: f32,
        amp: f32,
    },
    /// Smooth blotches `scale` metres across (worn fabric, dirt).
    Mottled {
        seed: u64,
        scale: f32,
        amp: f32,
    },
}

/// A shape with its tone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prim {
    pub shape: Shape,
    pub tone: Tone,
}

/// One object's canvas: grey values and coverage over its bounding box. Buffers keep their
/// capacity between frames, so a steady stream of frames does not allocate.
#[derive(Debug, Default)]
pub struct Sprite {
    pub x0: i32,
    pub y0: i32,
    pub w: usize,
    pub h: usize,
    pub val: Vec<u8>,
    pub cov: Vec<bool>,
}

impl Sprite {
    /// Paints `prims` in order (later ones over earlier ones). `origin` and `unit` anchor
    /// the patterns (see [`Tone`]).
    pub fn paint(&mut self, prims: &[Prim], origin: Pt, unit: f32) {
        let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
        for p in prims {
            let (a, b, c, d) = p.shape.bounds();
            (x0, y0, x1, y1) = (x0.min(a), y0.min(b), x1.max(c), y1.max(d));
        }
        if prims.is_empty() {
            (x0, y0, x1, y1) = (0, 0, 0, 0);
        }
        self.x0 = x0;
        self.y0 = y0;
        self.w = (x1 - x0).max(0) as usize;
        self.h = (y1 - y0).max(0) as usize;
        self.val.clear();
        self.val.resize(self.w * self.h, 0);
        self.cov.clear();
        self.cov.resize(self.w * self.h, false);
        for p in prims {
            self.fill(p, origin, unit);
        }
    }

    fn fill(&mut self, prim: &Prim, origin: Pt, unit: f32) {
        let (a, b, c, d) = prim.shape.bounds();
        let (ax, ay) = ((a - self.x0).max(0), (b - self.y0).max(0));
        let (bx, by) = (
            (c - self.x0).min(self.w as i32),
            (d - self.y0).min(self.h as i32),
        );
        for sy in ay..by {
            let py = (self.y0 + sy) as f32 + 0.5;
            if prim.tone.clip_y.is_some_and(|cy| py > cy) {
                continue;
            }
            for sx in ax..bx {
                let p = pt((self.x0 + sx) as f32 + 0.5, py);
                if prim.shape.contains(p) {
                    let i = sy as usize * self.w + sx as usize;
                    self.val[i] = prim.tone.shade(p, origin, unit).clamp(0.0, 255.0) as u8;
                    self.cov[i] = true;
                }
            }
        }
    }

    /// Width and height of the covered pixels' bounding box (0 x 0 when none are).
    pub fn extent(&self) -> (usize, usize) {
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for y in 0..self.h {
            for x in 0..self.w {
                if self.cov[y * self.w + x] {
                    (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                }
            }
        }
        if x0 == usize::MAX {
            (0, 0)
        } else {
            (x1 - x0 + 1, y1 - y0 + 1)
        }
    }

    /// Covered pixels.
    pub fn area(&self) -> usize {
        self.cov.iter().filter(|&&c| c).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prim(shape: Shape) -> Prim {
        Prim {
            shape,
            tone: Tone::flat(200.0),
        }
    }

    #[test]
    fn ellipse_covers_its_pixels() {
        let mut s = Sprite::default();
        let e = Shape::Ellipse {
            c: pt(10.0, 10.0),
            rx: 3.0,
            ry: 2.0,
        };
        s.paint(&[prim(e)], pt(0.0, 0.0), 1.0);
        // Pixel centres (x + 0.5) within the ellipse: x in 7..=12 on the middle rows.
        let row = |y: i32| -> Vec<i32> {
            (0..s.w as i32)
                .filter(|&x| s.cov[((y - s.y0) as usize) * s.w + x as usize])
                .map(|x| x + s.x0)
                .collect()
        };
        assert_eq!(row(9), vec![7, 8, 9, 10, 11, 12]);
        assert_eq!(
            s.val[((9 - s.y0) as usize) * s.w + (9 - s.x0) as usize],
            200
        );
        assert_eq!(
            s.area(),
            (0..s.h as i32).map(|y| row(y + s.y0).len()).sum::<usize>()
        );
    }

    #[test]
    fn polygon_either_winding() {
        let sq = [pt(0.0, 0.0), pt(4.0, 0.0), pt(4.0, 4.0), pt(0.0, 4.0)];
        let mut rev = sq;
        rev.reverse();
        for pts in [sq, rev] {
            let mut s = Sprite::default();
            s.paint(&[prim(Shape::poly(&pts))], pt(0.0, 0.0), 1.0);
            assert_eq!(s.area(), 16);
        }
    }

    #[test]
    fn capsule_and_clip() {
        let mut s = Sprite::default();
        let cap = Shape::Capsule {
            a: pt(5.0, 5.0),
            b: pt(5.0, 15.0),
            r: 1.0,
        };
        s.paint(&[prim(cap)], pt(0.0, 0.0), 1.0);
        let full = s.area();
        assert!(full >= 20, "{full}");
        let mut clipped = prim(cap);
        clipped.tone = clipped.tone.clipped_above(10.0);
        s.paint(&[clipped], pt(0.0, 0.0), 1.0);
        assert!(s.area() < full && s.area() > 0);
    }
}
