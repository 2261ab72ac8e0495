//! The static background, painted once per scene: a street seen from across the road
//! (facades with windows, pavements with slab joints in perspective, kerbs, asphalt with
//! lane markings) or a distant view over a car park. Static props (poles, parked cars,
//! tree trunks) are painted in too, and leave a depth map so that moving objects that
//! pass behind them are hidden where they should be.

use super::actors::{CarLook, Placement, Pole};
use super::raster::{Prim, Sprite, pt};
use super::rng::{self, Rng};

/// A pinhole camera over a flat ground: a person standing with their feet on row `y` is
/// `k * (y - horizon)` pixels tall, so sizes grow toward the bottom of the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The horizon row (pixels; may be above the image).
    pub horizon: f32,
    pub k: f32,
}

/// The height of the reference person the camera is calibrated on.
const REFERENCE_HEIGHT: f32 = 1.7;

impl Camera {
    /// Pixels per metre for an object standing on row `y`.
    pub fn ppm(&self, y: f32) -> f32 {
        (self.k * (y - self.horizon) / REFERENCE_HEIGHT).max(0.2)
    }

    /// A distance along the ground toward the camera, in metres, at row `y`: the ground
    /// is foreshortened about 2.5 times more than an upright object.
    pub fn ground_depth(&self, y: f32) -> f32 {
        2.5 * REFERENCE_HEIGHT / self.k * (y - self.horizon).max(0.1).ln()
    }
}

/// The two kinds of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Across a street: building facades, far pavement, two-lane road, near pavement.
    Street,
    /// Far away over a road and a car park: everything small.
    Distant,
}

/// Where things are in a view, in pixels of this frame size.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub style: Style,
    pub width: usize,
    pub height: usize,
    pub camera: Camera,
    /// Foot rows pedestrians walk on: far pavement and near pavement (low, high).
    pub far_walk: (f32, f32),
    pub near_walk: (f32, f32),
    /// Foot rows of the far and near traffic lanes.
    pub lanes: [f32; 2],
    /// Foot row of cars parked at the far kerb.
    pub parking: f32,
    /// Rows where the bands change: facade base, far kerb, near kerb (street) or skyline
    /// base, road top, road bottom (distant).
    bands: [f32; 3],
    /// The background grey of the far pavement (to dress pedestrians in low contrast).
    pub pavement_grey: f32,
    pub road_grey: f32,
    seed: u64,
    facades: Vec<Facade>,
    /// Zebra crossing column range, if any.
    pub crossing: Option<(f32, f32)>,
    /// Centre of the manhole cover in the road.
    manhole: (f32, f32),
}

#[derive(Debug, Clone, PartialEq)]
struct Facade {
    x0: f32,
    x1: f32,
    roof: f32,
    grey: f32,
    col_offset: f32,
    col_spacing: f32,
    shop: bool,
}

impl Layout {
    pub fn street(width: usize, height: usize, rng: &mut Rng, crossing: bool) -> Self {
        let h = height as f32;
        let w = width as f32;
        let camera = Camera {
            horizon: 0.089 * h,
            k: 0.315 * rng.range(0.95, 1.05),
        };
        let bands = [0.36 * h, 0.44 * h, 0.76 * h];
        let road = bands[2] - bands[1];
        let ppm_f = camera.ppm(bands[0]);
        let mut facades = Vec::new();
        let mut x = -rng.range(0.0, 0.2) * w;
        while x < w {
            let fw = rng.range(9.0, 22.0) * ppm_f;
            facades.push(Facade {
                x0: x,
                x1: x + fw,
                roof: rng.range(-0.05, 0.14) * h,
                grey: rng.range(105.0, 185.0),
                col_offset: rng.range(0.0, 2.0) * ppm_f,
                col_spacing: rng.range(2.4, 3.4) * ppm_f,
                shop: rng.chance(0.6),
            });
            x += fw;
        }
        let pavement_grey = rng.range(135.0, 165.0);
        let crossing = crossing.then(|| {
            let cx = rng.range(0.3, 0.7) * w;
            let half = 1.6 * camera.ppm(bands[1] + 0.5 * road);
            (cx - half, cx + half)
        });
        Layout {
            style: Style::Street,
            width,
            height,
            camera,
            far_walk: (bands[0] + 0.3 * (bands[1] - bands[0]), bands[1] - 0.01 * h),
            near_walk: (bands[2] + 0.2 * (h - bands[2]), h * 0.985),
            lanes: [bands[1] + 0.42 * road, bands[1] + 0.86 * road],
            parking: bands[1] + 0.12 * road,
            bands,
            pavement_grey,
            road_grey: rng.range(80.0, 100.0),
            seed: rng.next_u64(),
            facades,
            crossing,
            manhole: (
                rng.range(0.1, 0.9) * w,
                bands[1] + rng.range(0.2, 0.8) * road,
            ),
        }
    }

    pub fn distant(width: usize, height: usize, rng: &mut Rng) -> Self {
        let h = height as f32;
        let camera = Camera {
            horizon: 0.2 * h,
            k: 0.2 * rng.range(0.9, 1.1),
        };
        let bands = [0.25 * h, 0.33 * h, 0.41 * h];
        let road = bands[2] - bands[1];
        Layout {
            style: Style::Distant,
            width,
            height,
            camera,
            far_walk: (bands[2] + 0.01 * h, bands[2] + 0.035 * h),
            near_walk: (0.47 * h, 0.56 * h),
            lanes: [bands[1] + 0.45 * road, bands[1] + 0.92 * road],
            parking: 0.6 * h,
            bands,
            pavement_grey: rng.range(130.0, 150.0),
            road_grey: rng.range(80.0, 95.0),
            seed: rng.next_u64(),
            facades: Vec::new(),
            crossing: None,
            manhole: (-100.0, -100.0),
        }
    }

    /// The row of the near kerb (street) or the road's near edge (distant).
    pub fn near_kerb(&self) -> f32 {
        self.bands[2]
    }

    /// Texture scale: patterns are sized for 240 rows and grow with the frame.
    fn unit(&self) -> f32 {
        self.height as f32 / 240.0
    }

    /// The ground grey at row `y` before texture (for low-contrast clothing).
    pub fn ground_grey(&self, y: f32) -> f32 {
        if y >= self.bands[1] && y < self.bands[2] {
            self.road_grey
        } else {
            self.pavement_grey
        }
    }

    fn pixel(&self, x: f32, y: f32) -> f32 {
        match self.style {
            Style::Street => self.street_pixel(x, y),
            Style::Distant => self.distant_pixel(x, y),
        }
    }

    fn street_pixel(&self, x: f32, y: f32) -> f32 {
        let [base, far_kerb, near_kerb] = self.bands;
        let cam = &self.camera;
        let s = self.seed;
        if y < base {
            return match self.facades.iter().find(|f| x >= f.x0 && x < f.x1) {
                Some(f) if y >= f.roof => self.facade_pixel(f, x, y),
                _ => sky(s, x, y, self.height as f32),
            };
        }
        let ppm = cam.ppm(y);
        let kerb_face = (0.14 * ppm).max(1.0);
        if y < far_kerb {
            // Shadow at the foot of the facades.
            let shade = 1.0 - 0.18 * (1.0 - (y - base) / (0.5 * ppm).max(1.0)).max(0.0);
            return shade * self.paving(x, y, self.pavement_grey, 0.6);
        }
        if y < far_kerb + kerb_face {
            let top = y < far_kerb + 0.35 * kerb_face;
            return if top { 190.0 } else { 150.0 } + 6.0 * rng::fbm(s ^ 7, x, y, 4.0, 2);
        }
        if y < near_kerb {
            return self.road_pixel(x, y);
        }
        if y < near_kerb + (0.06 * ppm).max(1.0) {
            return 195.0 + 5.0 * rng::fbm(s ^ 7, x, y, 4.0, 2);
        }
        self.paving(x, y, self.pavement_grey + 8.0, 0.6)
    }

    fn facade_pixel(&self, f: &Facade, x: f32, y: f32) -> f32 {
        let base = self.bands[0];
        let ppm = self.camera.ppm(base);
        let s = self.seed ^ (f.x0.to_bits() as u64);
        let u = self.unit();
        let mut g = f.grey
            + 9.0 * rng::fbm(s, x, y, 14.0 * u, 3)
            + 7.0 * rng::fbm(s ^ 4, x * 4.0, y * 0.25, 14.0 * u, 2)
            + 4.0 * (rng::white(s, x as i32, y as i32) - 0.5);
        if x - f.x0 < 1.0 || f.x1 - x < 1.0 {
            return g * 0.55;
        }
        // A drainpipe down one side of the building.
        let pipe = f.x1 - 0.4 * ppm;
        if (x - pipe).abs() < (0.07 * ppm).max(0.5) {
            return 0.6 * f.grey + 8.0 * ((x - pipe) / (0.07 * ppm).max(0.5));
        }
        if y - f.roof < (0.3 * ppm).max(1.0) {
            return g + 25.0; // roof edge, lit from above
        }
        let floor_h = 3.1 * ppm;
        let above = base - y;
        let floor = (above / floor_h).floor();
        let in_floor = above / floor_h - floor;
        let col = ((x - f.x0 - f.col_offset) / f.col_spacing).floor();
        let in_col = (x - f.x0 - f.col_offset) / f.col_spacing - col;
        if in_floor > 0.96 {
            g += 14.0; // cornice
        }
        let win_w = 1.25 * ppm / f.col_spacing;
        let (c0, c1) = (0.5 - win_w / 2.0, 0.5 + win_w / 2.0);
        let h = rng::hash2(s, (floor as i64 as u64) << 20 ^ col as i64 as u64);
        if floor == 0.0 && f.shop {
            if in_floor > 0.12 && in_floor < 0.78 {
                let door = h % 4 == 0 && in_col > 0.3 && in_col < 0.7;
                return if door {
                    28.0
                } else {
                    let glass =
                        45.0 + 30.0 * (0.78 - in_floor) + 10.0 * rng::fbm(s ^ 3, x, y, 9.0, 2);
                    if (in_col - 0.02).abs() < 0.02 {
                        g * 0.6
                    } else {
                        glass
                    }
                };
            }
            if (0.78..0.9).contains(&in_floor) {
                // The shop sign, with lettering.
                let sign = 60.0 + (h % 5) as f32 * 25.0;
                let letter = (0.8..0.88).contains(&in_floor)
                    && rng::hash2(s ^ 17, (x / (0.25 * ppm).max(1.0)) as u64) % 3 != 0
                    && (0.2..0.8).contains(&in_col);
                return if letter { 255.0 - sign } else { sign };
            }
            return g;
        }
        if in_floor > 0.3 && in_floor < 0.78 && in_col > c0 && in_col < c1 {
            let edge =
                !(0.34..=0.74).contains(&in_floor) || in_col < c0 + 0.03 || in_col > c1 - 0.03;
            if edge {
                return g + 22.0; // window frame and sill
            }
            let dark = 30.0 + (h % 40) as f32;
            let glass = dark + 40.0 * (in_floor - 0.34) * if h & 64 == 0 { 1.0 } else { 0.2 };
            return match (h >> 8) % 4 {
                // Venetian blinds.
                1 if (y / (0.12 * ppm).max(1.5)).floor() as i64 % 2 == 0 => glass + 45.0,
                1 => glass + 25.0,
                // Curtains drawn to the sides.
                2 if !(c0 + 0.3 * win_w..c1 - 0.3 * win_w).contains(&in_col) => glass + 55.0,
                _ => glass,
            };
        }
        g
    }

    /// Paving slabs `slab` metres square, joints darker, in perspective.
    fn paving(&self, x: f32, y: f32, grey: f32, slab: f32) -> f32 {
        let cam = &self.camera;
        let s = self.seed ^ 11;
        let u = self.unit();
        let mut g = grey
            + 8.0 * rng::fbm(s, x, y, 18.0 * u, 3)
            + 10.0 * (rng::fbm(s ^ 3, x, y, 9.0 * u, 2) - 0.55).max(0.0) * -3.0
            + 5.0 * (rng::white(s, x as i32, y as i32) - 0.5);
        let cx = self.width as f32 / 2.0;
        let depth = |y: f32| cam.ground_depth(y) / slab;
        let across = |x: f32| (x - cx) / cam.ppm(y) / slab;
        if depth(y).floor() != depth(y + 1.0).floor()
            || across(x).floor() != across(x + 1.0).floor()
        {
            g -= 16.0;
        }
        g
    }

    fn road_pixel(&self, x: f32, y: f32) -> f32 {
        let [_, far_kerb, near_kerb] = self.bands;
        let cam = &self.camera;
        let s = self.seed ^ 13;
        let ppm = cam.ppm(y);
        let mut g = self.road_grey
            + 9.0 * rng::fbm(s, x, y, 30.0, 3)
            + 7.0 * (rng::white(s, x as i32, y as i32) - 0.5);
        let u = self.unit();
        g += 5.0 * rng::fbm(s ^ 5, x * 0.2, y * 2.0, 6.0 * u, 2);
        // Tyres polish two darker tracks per lane.
        for lane in self.lanes {
            for track in [lane - 0.1 * ppm, lane - 0.55 * ppm] {
                let d = (y - track) / (0.12 * ppm).max(0.7);
                g -= 7.0 * (-d * d).exp();
            }
        }
        // Patched asphalt in some cells of a 4 m x 1.5 m grid.
        let (cx, cz) = (
            ((x - self.width as f32 / 2.0) / ppm / 4.0).floor(),
            (cam.ground_depth(y) / 1.5).floor(),
        );
        let cell = rng::hash2(s ^ 21, ((cx as i64 as u64) << 24) ^ cz as i64 as u64);
        if cell % 7 == 0 {
            g += if cell & 256 == 0 { 9.0 } else { -8.0 };
        }
        // A manhole cover.
        let (mx, my) = self.manhole;
        let mp = cam.ppm(my);
        let (dx, dy) = (
            (x - mx) / (0.35 * mp),
            (y - my) / (0.35 * mp / 2.5).max(0.8),
        );
        let d = dx * dx + dy * dy;
        if d < 1.0 {
            g = if d > 0.6 {
                45.0
            } else {
                95.0 + 12.0 * ((x / 2.0).floor() % 2.0)
            };
        }
        let road = near_kerb - far_kerb;
        let centre = far_kerb + 0.52 * road;
        let half_line = (0.06 * ppm).max(0.5);
        let along = (x - self.width as f32 / 2.0) / ppm;
        if (y - centre).abs() < half_line && along.rem_euclid(6.0) < 3.0 {
            g = 175.0 + 8.0 * rng::fbm(s ^ 1, x, y, 3.0, 2);
        }
        if let Some((x0, x1)) = self.crossing {
            let stripe = (cam.ground_depth(y) / 0.5).rem_euclid(2.0) < 1.0;
            if x >= x0 && x < x1 && stripe && y > far_kerb + 0.05 * road {
                g = 185.0 + 10.0 * rng::fbm(s ^ 2, x, y, 6.0, 2);
            }
        }
        // Gutter shadow along the near kerb.
        if near_kerb - y < 0.15 * ppm {
            g *= 0.8;
        }
        g
    }

    fn distant_pixel(&self, x: f32, y: f32) -> f32 {
        let [skyline, road_top, road_bottom] = self.bands;
        let s = self.seed;
        let h = self.height as f32;
        let ridge = skyline - (0.06 + 0.05 * rng::fbm(s ^ 5, x, 0.0, 0.15 * h, 3)) * h;
        if y < ridge {
            return sky(s, x, y, h);
        }
        if y < skyline {
            // Distant trees and roofs.
            return 95.0 + 18.0 * rng::fbm(s ^ 6, x, y, 3.0, 3);
        }
        if y < road_top {
            return 112.0 + 14.0 * rng::fbm(s ^ 8, x * 0.3, y * 1.5, 4.0, 4);
        }
        if y < road_bottom {
            return self.road_pixel(x, y);
        }
        if y < road_bottom + 0.04 * h {
            return self.paving(x, y, self.pavement_grey + 20.0, 0.8);
        }
        // Car park: concrete with bay lines.
        let cam = &self.camera;
        let mut g = self.paving(x, y, self.pavement_grey, 3.0);
        let along = (x - self.width as f32 / 2.0) / cam.ppm(y);
        let bay = along.rem_euclid(2.6) < 0.12;
        let row = (cam.ground_depth(y) / 5.5).rem_euclid(2.0);
        if bay && row < 1.0 {
            g = 200.0;
        }
        g
    }
}

fn sky(seed: u64, x: f32, y: f32, h: f32) -> f32 {
    205.0 + 20.0 * (1.0 - y / (0.3 * h)).clamp(0.0, 1.0) + 6.0 * rng::fbm(seed ^ 9, x, y, 40.0, 3)
}

/// Static scenery drawn into the background.
#[derive(Debug, Clone, PartialEq)]
pub enum Prop {
    Pole {
        foot_x: f32,
        foot_y: f32,
        pole: Pole,
    },
    ParkedCar {
        foot_x: f32,
        foot_y: f32,
        dir: f32,
        look: CarLook,
    },
    /// A tree trunk (its swaying crown is drawn per frame).
    Trunk {
        foot_x: f32,
        foot_y: f32,
        height: f32,
    },
    /// A litter bin or a bollard on the pavement.
    Bin {
        foot_x: f32,
        foot_y: f32,
        tone: f32,
        bollard: bool,
    },
}

/// The painted background and the depth of the static props in it.
pub struct Background {
    pub width: usize,
    pub height: usize,
    /// Grey levels, `width * height`, packed.
    pub grey: Vec<u8>,
    /// Per pixel, 0 where no prop is, else the prop's depth code (see [`depth_code`]):
    /// a moving object with a smaller code (farther away) is hidden there.
    pub occluder: Vec<u16>,
}

/// Depth order as a number: objects standing lower in the image are nearer.
pub fn depth_code(foot_y: f32) -> u16 {
    ((foot_y.max(0.0) * 8.0) as u32 + 1).min(u16::MAX as u32) as u16
}

impl Background {
    pub fn paint(layout: &Layout, props: &[Prop]) -> Self {
        let (w, h) = (layout.width, layout.height);
        let mut buf = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                buf[y * w + x] = layout.pixel(x as f32 + 0.5, y as f32 + 0.5);
            }
        }
        let mut occluder = vec![0u16; w * h];
        let mut prims = Vec::new();
        let mut sprite = Sprite::default();
        let mut order: Vec<&Prop> = props.iter().collect();
        order.sort_by(|a, b| prop_foot(a).1.total_cmp(&prop_foot(b).1));
        for prop in order {
            let (fx, fy) = prop_foot(prop);
            let at = Placement {
                foot: pt(fx, fy),
                ppm: layout.camera.ppm(fy),
                dir: if let Prop::ParkedCar { dir, .. } = prop {
                    *dir
                } else {
                    1.0
                },
            };
            prims.clear();
            match prop {
                Prop::Pole { pole, .. } => pole.prims(&at, &mut prims),
                Prop::ParkedCar { look, .. } => {
                    let shadow = Shadow {
                        cx: at.foot.x,
                        cy: at.foot.y - 0.1 * at.ppm,
                        rx: look.length * 0.55 * at.ppm,
                        ry: 0.35 * at.ppm,
                        depth: 0.6,
                    };
                    shadow.apply(w, h, |j, f| buf[j] *= f);
                    look.prims(&at, 0.0, &mut prims)
                }
                Prop::Trunk { height, .. } => trunk_prims(&at, *height, &mut prims),
                Prop::Bin { tone, bollard, .. } => bin_prims(&at, *tone, *bollard, &mut prims),
            }
            sprite.paint(&prims, at.foot, at.ppm);
            let code = depth_code(fy);
            for sy in 0..sprite.h {
                let y = sprite.y0 + sy as i32;
                if y < 0 || y >= h as i32 {
                    continue;
                }
                for sx in 0..sprite.w {
                    let x = sprite.x0 + sx as i32;
                    let i = sy * sprite.w + sx;
                    if x >= 0 && x < w as i32 && sprite.cov[i] {
                        let j = y as usize * w + x as usize;
                        buf[j] = sprite.val[i] as f32;
                        occluder[j] = code;
                    }
                }
            }
        }
        vignette(&mut buf, w, h);
        let grey = blur3(&buf, w, h)
            .into_iter()
            .map(|v| v.round().clamp(0.0, 255.0) as u8)
            .collect();
        Background {
            width: w,
            height: h,
            grey,
            occluder,
        }
    }
}

fn prop_foot(p: &Prop) -> (f32, f32) {
    match *p {
        Prop::Pole { foot_x, foot_y, .. }
        | Prop::ParkedCar { foot_x, foot_y, .. }
        | Prop::Trunk { foot_x, foot_y, .. }
        | Prop::Bin { foot_x, foot_y, .. } => (foot_x, foot_y),
    }
}

fn trunk_prims(at: &Placement, height: f32, out: &mut Vec<Prim>) {
    use super::raster::{Pattern, Shape, Tone};
    let bark = Tone::flat(55.0).with_pattern(Pattern::Stripes {
        period: 0.05,
        amp: 6.0,
    });
    out.push(Prim {
        shape: Shape::poly(&[
            at.at(-0.16, 0.0),
            at.at(0.16, 0.0),
            at.at(0.1, height),
            at.at(-0.1, height),
        ]),
        tone: bark,
    });
}

fn bin_prims(at: &Placement, tone: f32, bollard: bool, out: &mut Vec<Prim>) {
    use super::raster::{Shape, Tone};
    let (half, height) = if bollard { (0.08, 0.9) } else { (0.3, 1.0) };
    let body = Tone::flat(tone).with_grad(-20.0 / (height * at.ppm).max(1.0), at.foot.y);
    out.push(Prim {
        shape: Shape::poly(&[
            at.at(-half, 0.0),
            at.at(half, 0.0),
            at.at(half * 1.05, height),
            at.at(-half * 1.05, height),
        ]),
        tone: body,
    });
    out.push(Prim {
        shape: Shape::Ellipse {
            c: at.at(0.0, height),
            rx: (half * 1.1 * at.ppm).max(0.5),
            ry: (0.08 * at.ppm).max(0.5),
        },
        tone: Tone::flat(tone + 35.0),
    });
}

/// A soft contact shadow: the ground darkened in an ellipse, most at the centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shadow {
    pub cx: f32,
    pub cy: f32,
    pub rx: f32,
    pub ry: f32,
    /// The factor the centre is multiplied by.
    pub depth: f32,
}

impl Shadow {
    /// Calls `f(index, factor)` for every pixel of a `w` x `h` image in the shadow.
    pub fn apply(&self, w: usize, h: usize, mut f: impl FnMut(usize, f32)) {
        let (rx, ry) = (self.rx.max(0.5), self.ry.max(0.5));
        let x0 = (self.cx - rx).floor().clamp(0.0, w as f32) as usize;
        let x1 = (self.cx + rx).ceil().clamp(0.0, w as f32) as usize;
        let y0 = (self.cy - ry).floor().clamp(0.0, h as f32) as usize;
        let y1 = (self.cy + ry).ceil().clamp(0.0, h as f32) as usize;
        for y in y0..y1 {
            for x in x0..x1 {
                let dx = (x as f32 + 0.5 - self.cx) / rx;
                let dy = (y as f32 + 0.5 - self.cy) / ry;
                let d = dx * dx + dy * dy;
                if d < 1.0 {
                    f(y * w + x, 1.0 - (1.0 - self.depth) * (1.0 - d).sqrt());
                }
            }
        }
    }
}

/// Lens fall-off: CCTV lenses darken the corners.
fn vignette(buf: &mut [f32], w: usize, h: usize) {
    let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
    let r2 = cx * cx + cy * cy;
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
            buf[y * w + x] *= 1.0 - 0.28 * (dx * dx + dy * dy) / r2;
        }
    }
}

/// A 3x3 binomial blur (the optics), edges clamped.
pub fn blur3(src: &[f32], w: usize, h: usize) -> Vec<f32> {
    let mut tmp = vec![0f32; w * h];
    for y in 0..h {
        let row = &src[y * w..(y + 1) * w];
        for x in 0..w {
            let l = row[x.saturating_sub(1)];
            let r = row[(x + 1).min(w - 1)];
            tmp[y * w + x] = 0.25 * l + 0.5 * row[x] + 0.25 * r;
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        let (u, d) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            out[y * w + x] = 0.25 * tmp[u * w + x] + 0.5 * tmp[y * w + x] + 0.25 * tmp[d * w + x];
        }
    }
    out
}
