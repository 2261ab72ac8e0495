//! Simple moving-shape frames for the core's tests and benches: a textured background
//! with sensor noise, "people" (tall textured boxes) and "cars" (wide boxes with a dark
//! window band), moving in straight lines, optionally stopping for a while.
#![allow(dead_code)]

use vigil::frame::Frame;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Person,
    Car,
}

#[derive(Debug, Clone, Copy)]
pub struct Shape {
    pub kind: Kind,
    pub x: f32,
    pub y: f32,
    pub vx: f32,
    pub vy: f32,
    pub w: u32,
    pub h: u32,
    /// Grey level of the body.
    pub grey: u8,
    /// Frames `[start, end)` during which the shape stands still.
    pub stop: Option<(u32, u32)>,
    /// Reverse direction at the image edges instead of leaving.
    pub bounce: bool,
}

impl Shape {
    pub fn person(x: f32, y: f32, vx: f32) -> Self {
        Shape {
            kind: Kind::Person,
            x,
            y,
            vx,
            vy: 0.0,
            w: 9,
            h: 24,
            grey: 40,
            stop: None,
            bounce: false,
        }
    }

    pub fn car(x: f32, y: f32, vx: f32) -> Self {
        Shape {
            kind: Kind::Car,
            x,
            y,
            vx,
            vy: 0.0,
            w: 48,
            h: 22,
            grey: 200,
            stop: None,
            bounce: false,
        }
    }

    /// The benches' street of five people and three cars, all bouncing off the image
    /// borders, laid out for a `width`-pixel-wide frame (320 is the unit).
    pub fn street(width: usize) -> Vec<Shape> {
        let k = width as f32 / 320.0;
        let mut shapes = vec![
            Shape::person(20.0, 150.0, 1.5),
            Shape::person(200.0, 190.0, -1.2),
            Shape::person(120.0, 110.0, 1.0),
            Shape::person(280.0, 205.0, -1.6),
            Shape::person(60.0, 90.0, 0.8),
            Shape::car(60.0, 20.0, 2.0),
            Shape::car(250.0, 50.0, -2.4),
            Shape::car(150.0, 130.0, 1.8),
        ];
        for s in &mut shapes {
            (s.x, s.y, s.vx) = (s.x * k, s.y * k, s.vx * k);
            (s.w, s.h) = ((s.w as f32 * k) as u32, (s.h as f32 * k) as u32);
            s.bounce = true;
        }
        shapes
    }

    /// Top-left at frame `n`.
    pub fn position(&self, n: u32, width: usize, height: usize) -> (f32, f32) {
        let moving = match self.stop {
            Some((a, b)) if n >= b => n - (b - a),
            Some((a, _)) if n >= a => a,
            _ => n,
        } as f32;
        let (mut x, mut y) = (self.x + self.vx * moving, self.y + self.vy * moving);
        if self.bounce {
            x = fold(x, (width as f32 - self.w as f32).max(1.0));
            y = fold(y, (height as f32 - self.h as f32).max(1.0));
        }
        (x, y)
    }
}

fn fold(v: f32, max: f32) -> f32 {
    let period = 2.0 * max;
    let m = v.rem_euclid(period);
    if m > max { period - m } else { m }
}

fn hash(mut x: u64) -> u64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51afd7ed558ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ceb9fe1a85ec53);
    x ^ (x >> 33)
}

/// Frame `n` of a scene: background texture, shapes, noise of about +-`noise` levels,
/// plus `brightness` added everywhere.
pub fn render(
    width: usize,
    height: usize,
    shapes: &[Shape],
    n: u32,
    noise: u8,
    brightness: i32,
) -> Vec<u8> {
    let mut img = vec![0u8; width * height];
    for y in 0..height {
        for x in 0..width {
            let tex = ((x / 6 + y / 5) % 3) as i32 * 6 + (y * 40 / height) as i32;
            img[y * width + x] = (90 + tex).clamp(0, 255) as u8;
        }
    }
    for s in shapes {
        let (sx, sy) = s.position(n, width, height);
        let (x0, y0) = (sx.round() as i64, sy.round() as i64);
        for j in 0..s.h as i64 {
            for i in 0..s.w as i64 {
                let (x, y) = (x0 + i, y0 + j);
                if x < 0 || y < 0 || x >= width as i64 || y >= height as i64 {
                    continue;
                }
                let v = match s.kind {
                    Kind::Person => i32::from(s.grey) + ((i / 2 + j / 3) % 2) as i32 * 25,
                    Kind::Car if j > 3 && j < 9 => 30,
                    Kind::Car if j >= s.h as i64 - 4 && (i < 10 || i > s.w as i64 - 11) => 15,
                    Kind::Car => i32::from(s.grey),
                };
                img[y as usize * width + x as usize] = v.clamp(0, 255) as u8;
            }
        }
    }
    let amp = u64::from(noise) * 2 + 1;
    for (i, p) in img.iter_mut().enumerate() {
        let r = (hash((u64::from(n) << 32) ^ i as u64) % amp) as i32 - i32::from(noise);
        *p = (i32::from(*p) + r + brightness).clamp(0, 255) as u8;
    }
    img
}

pub fn frame(width: usize, height: usize, shapes: &[Shape], n: u32) -> Frame {
    Frame::from_vec(
        width,
        height,
        render(width, height, shapes, n, 3, 0),
        u64::from(n),
    )
    .unwrap()
}

/// The model the shape tests use (features of the shapes above at 320x240, after
/// vigil-mode detection).
pub fn shape_model() -> vigil::core::ClassifierModel {
    vigil::core::ClassifierModel::from_toml_str(
        r#"
features = ["log_area", "aspect"]
reject_distance = 4.0
[[class]]
class = "human"
mean = [-1.0, 2.6]
covariance = [[0.3, 0.0], [0.0, 0.4]]
[[class]]
class = "vehicle"
mean = [0.4, 0.47]
covariance = [[0.3, 0.0], [0.0, 0.02]]
"#,
    )
    .unwrap()
}

/// A Y4M (mono) clip of `frames` frames of `shapes`, and its ground truth in
/// MOTChallenge form (ids 1.., class 1 = person, 3 = vehicle).
pub fn clip(width: usize, height: usize, shapes: &[Shape], frames: u32) -> (Vec<u8>, String) {
    let mut y4m = format!("YUV4MPEG2 W{width} H{height} F15:1 Ip A1:1 Cmono\n").into_bytes();
    let mut gt = String::new();
    for n in 0..frames {
        y4m.extend_from_slice(b"FRAME\n");
        y4m.extend_from_slice(&render(width, height, shapes, n, 3, 0));
        for (k, s) in shapes.iter().enumerate() {
            let (x, y) = s.position(n, width, height);
            let (x0, y0) = (x.round().max(0.0), y.round().max(0.0));
            let x1 = (x.round() + s.w as f32).min(width as f32);
            let y1 = (y.round() + s.h as f32).min(height as f32);
            if x1 > x0 && y1 > y0 {
                let class = if s.kind == Kind::Person { 1 } else { 3 };
                gt.push_str(&format!(
                    "{},{},{x0},{y0},{},{},1,{class},1\n",
                    n + 1,
                    k + 1,
                    x1 - x0,
                    y1 - y0
                ));
            }
        }
    }
    (y4m, gt)
}
