//! What moves: pedestrians as articulated silhouettes with a gait cycle, and cars as
//! body, cabin, windows and wheels. Models are built in the object's own metres (x
//! forward, y up from the ground) and placed in the image by an anchor (the foot point),
//! a scale (pixels per metre at that depth) and a heading (+1 right, -1 left).

use super::raster::{Pattern, Prim, Pt, Shape, Tone, pt};
use super::rng::Rng;

/// Where and how big an object is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The foot point (bottom centre) in image pixels.
    pub foot: Pt,
    /// Pixels per metre at that depth.
    pub ppm: f32,
    /// +1 facing right, -1 facing left.
    pub dir: f32,
}

impl Placement {
    /// The image point of local (`x` forward, `y` up) metres.
    pub fn at(&self, x: f32, y: f32) -> Pt {
        pt(
            self.foot.x + self.dir * x * self.ppm,
            self.foot.y - y * self.ppm,
        )
    }
}

/// A pedestrian's looks: body size and clothes.
#[derive(Debug, Clone, PartialEq)]
pub struct Walker {
    /// Standing height in metres.
    pub height: f32,
    /// Breadth relative to an average build.
    pub build: f32,
    pub skin: f32,
    pub hair: f32,
    pub upper: Tone,
    pub lower: Tone,
    pub shoes: f32,
    /// A dress or long coat instead of trousers.
    pub dress: bool,
    /// Gait cycle length (two steps) in metres.
    pub cycle: f32,
    /// Arm swing amplitude in radians.
    pub arm_swing: f32,
}

fn clothing_pattern(rng: &mut Rng, amp: f32) -> Pattern {
    match rng.int(0, 5) {
        0 => Pattern::Stripes {
            period: rng.range(0.08, 0.2),
            amp,
        },
        1 => Pattern::Checks {
            period: rng.range(0.08, 0.15),
            amp: amp * 0.7,
        },
        2 | 3 => Pattern::Mottled {
            seed: rng.next_u64(),
            scale: rng.range(0.05, 0.15),
            amp,
        },
        _ => Pattern::Plain,
    }
}

impl Walker {
    /// A random pedestrian. With `blend_with`, the clothes are within a few grey levels of
    /// that background grey (the hard, low-contrast case).
    pub fn random(rng: &mut Rng, blend_with: Option<f32>) -> Self {
        let height = rng.range(1.55, 1.92);
        let tone = |rng: &mut Rng| match blend_with {
            Some(bg) => (bg + rng.range(7.0, 14.0) * rng.sign()).clamp(10.0, 245.0),
            None => rng.range_of(&[(25.0, 60.0), (60.0, 120.0), (120.0, 200.0), (190.0, 235.0)]),
        };
        let amp = if blend_with.is_some() {
            3.0
        } else {
            rng.range(6.0, 18.0)
        };
        let upper = Tone::flat(tone(rng)).with_pattern(clothing_pattern(rng, amp));
        let lower = Tone::flat(tone(rng)).with_pattern(clothing_pattern(rng, amp * 0.6));
        Walker {
            height,
            build: rng.range(0.88, 1.18),
            skin: rng.range(70.0, 190.0),
            hair: rng.range(15.0, 130.0),
            upper,
            lower,
            shoes: rng.range(15.0, 80.0),
            dress: rng.chance(0.18),
            cycle: height * rng.range(0.78, 0.9),
            arm_swing: rng.range(0.2, 0.42),
        }
    }

    /// The walker's shapes at gait `phase` (radians), far limbs first.
    pub fn prims(&self, at: &Placement, phase: f32, out: &mut Vec<Prim>) {
        let h = self.height;
        let b = self.build;
        let leg = |ph: f32| -> (Pt2, Pt2, Pt2) {
            let th = 0.36 * ph.sin();
            let flex = 0.08 + 0.75 * (ph + 0.6).cos().max(0.0).powi(2);
            let knee = Pt2(0.245 * h * th.sin(), -0.245 * h * th.cos());
            let sh = th - flex;
            let ankle = Pt2(knee.0 + 0.25 * h * sh.sin(), knee.1 - 0.25 * h * sh.cos());
            (knee, ankle, Pt2(ankle.0 + 0.11 * h, ankle.1 - 0.005 * h))
        };
        let near = leg(phase);
        let far = leg(phase + std::f32::consts::PI);
        // The standing foot touches the ground: lift the hips so the lowest ankle sits at
        // ankle height. This also gives the body its natural bob.
        let hip_y = 0.04 * h - near.1.1.min(far.1.1);
        let hip = Pt2(0.0, hip_y);
        let shoulder = Pt2(0.025 * h, hip_y + 0.29 * h);
        let px = |p: Pt2| at.at(p.0, p.1);
        let rel = |o: Pt2, p: Pt2| at.at(o.0 + p.0, o.1 + p.1);
        let shade_ppm = at.ppm * h;
        let grad = |tone: Tone| tone.with_grad(-14.0 / shade_ppm.max(1.0), at.foot.y - shade_ppm);
        let dim = |tone: Tone, by: f32| Tone {
            base: tone.base - by,
            ..tone
        };
        let upper = grad(self.upper);
        let lower = grad(self.lower);
        let skin = Tone::flat(self.skin);

        let arm = |ph: f32, tone: Tone, skin: Tone, out: &mut Vec<Prim>| {
            let a = -self.arm_swing * ph.sin();
            let elbow = Pt2(
                shoulder.0 + 0.185 * h * a.sin(),
                shoulder.1 - 0.185 * h * a.cos(),
            );
            let fa = a + 0.2 + 0.35 * (-ph).sin().max(0.0) * self.arm_swing / 0.3;
            let wrist = Pt2(elbow.0 + 0.16 * h * fa.sin(), elbow.1 - 0.16 * h * fa.cos());
            out.push(capsule(
                px(shoulder),
                px(elbow),
                0.034 * h * b * at.ppm,
                tone,
            ));
            out.push(capsule(px(elbow), px(wrist), 0.027 * h * at.ppm, tone));
            out.push(ellipse(
                px(wrist),
                0.024 * h * at.ppm,
                0.028 * h * at.ppm,
                skin,
            ));
        };
        let limb = |l: (Pt2, Pt2, Pt2), tone: Tone, shoes: Tone, out: &mut Vec<Prim>| {
            let (knee, ankle, toe) = l;
            out.push(capsule(
                px(hip),
                rel(hip, knee),
                0.05 * h * b * at.ppm,
                tone,
            ));
            out.push(capsule(
                rel(hip, knee),
                rel(hip, ankle),
                0.036 * h * at.ppm,
                tone,
            ));
            out.push(capsule(
                rel(hip, Pt2(ankle.0 - 0.02 * h, ankle.1)),
                rel(hip, toe),
                0.022 * h * at.ppm,
                shoes,
            ));
        };

        arm(phase, dim(upper, 22.0), dim(skin, 22.0), out);
        limb(far, dim(lower, 20.0), Tone::flat(self.shoes - 10.0), out);
        limb(near, lower, Tone::flat(self.shoes), out);
        if self.dress {
            let (w0, w1) = (0.09 * h * b, 0.13 * h * b);
            out.push(poly(
                &[
                    px(Pt2(-w0, hip_y + 0.04 * h)),
                    px(Pt2(w0, hip_y + 0.04 * h)),
                    px(Pt2(w1, hip_y - 0.22 * h)),
                    px(Pt2(-w1, hip_y - 0.22 * h)),
                ],
                lower,
            ));
        }
        // Pelvis and torso (side view: narrower than a frontal chest).
        out.push(ellipse(
            px(Pt2(0.0, hip_y + 0.02 * h)),
            0.085 * h * b * at.ppm,
            0.06 * h * at.ppm,
            lower,
        ));
        out.push(poly(
            &[
                px(Pt2(-0.085 * h * b, hip_y + 0.03 * h)),
                px(Pt2(0.07 * h * b, hip_y + 0.03 * h)),
                px(Pt2(shoulder.0 + 0.07 * h * b, shoulder.1 - 0.01 * h)),
                px(Pt2(shoulder.0 + 0.03 * h * b, shoulder.1 + 0.02 * h)),
                px(Pt2(shoulder.0 - 0.06 * h * b, shoulder.1 + 0.02 * h)),
                px(Pt2(shoulder.0 - 0.085 * h * b, shoulder.1 - 0.02 * h)),
            ],
            upper,
        ));
        // Neck and head, hair over the top and back of the head.
        let head = Pt2(shoulder.0 + 0.012 * h, shoulder.1 + 0.115 * h);
        out.push(capsule(
            px(Pt2(shoulder.0, shoulder.1)),
            px(Pt2(head.0, head.1 - 0.05 * h)),
            0.027 * h * at.ppm,
            skin,
        ));
        let (hrx, hry) = (0.06 * h * at.ppm, 0.07 * h * at.ppm);
        out.push(ellipse(px(head), hrx, hry, skin));
        let hair_c = px(Pt2(head.0 - 0.012 * h, head.1 + 0.008 * h));
        out.push(ellipse(
            hair_c,
            hrx * 1.05,
            hry * 1.02,
            Tone::flat(self.hair).clipped_above(px(head).y - 0.15 * hry),
        ));
        arm(phase + std::f32::consts::PI, upper, skin, out);
    }
}

/// A point in local metres.
#[derive(Debug, Clone, Copy)]
struct Pt2(f32, f32);

fn capsule(a: Pt, b: Pt, r: f32, tone: Tone) -> Prim {
    Prim {
        // Below half a pixel a limb would vanish between pixel centres.
        shape: Shape::Capsule {
            a,
            b,
            r: r.max(0.5),
        },
        tone,
    }
}

fn ellipse(c: Pt, rx: f32, ry: f32, tone: Tone) -> Prim {
    Prim {
        shape: Shape::Ellipse {
            c,
            rx: rx.max(0.5),
            ry: ry.max(0.5),
        },
        tone,
    }
}

fn poly(pts: &[Pt], tone: Tone) -> Prim {
    Prim {
        shape: Shape::poly(pts),
        tone,
    }
}

/// Body styles, by their silhouettes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CarKind {
    Saloon,
    Hatchback,
    Van,
}

/// A car's looks.
#[derive(Debug, Clone, PartialEq)]
pub struct CarLook {
    pub kind: CarKind,
    /// Length and height in metres.
    pub length: f32,
    pub height: f32,
    pub body: f32,
    pub window: f32,
    pub rim: f32,
    pub dirt_seed: u64,
    /// Someone at the wheel (a dark head behind the side window); not in parked cars.
    pub driver: bool,
}

impl CarLook {
    pub fn random(rng: &mut Rng) -> Self {
        let kind = rng.pick(&[
            CarKind::Saloon,
            CarKind::Saloon,
            CarKind::Hatchback,
            CarKind::Hatchback,
            CarKind::Van,
        ]);
        let (length, height) = match kind {
            CarKind::Saloon => (rng.range(4.3, 4.9), rng.range(1.4, 1.5)),
            CarKind::Hatchback => (rng.range(3.7, 4.3), rng.range(1.42, 1.55)),
            CarKind::Van => (rng.range(4.6, 5.3), rng.range(1.85, 2.15)),
        };
        CarLook {
            kind,
            length,
            height,
            body: rng.range_of(&[(20.0, 50.0), (70.0, 120.0), (130.0, 180.0), (190.0, 235.0)]),
            window: rng.range(25.0, 70.0),
            rim: rng.range(100.0, 180.0),
            dirt_seed: rng.next_u64(),
            driver: true,
        }
    }

    /// The car's shapes, body first, wheels last. `wheel_turn` (radians) turns the hubs.
    pub fn prims(&self, at: &Placement, wheel_turn: f32, out: &mut Vec<Prim>) {
        let (l, h) = (self.length, self.height);
        let p = |x: f32, y: f32| at.at(x * l, y);
        let body = Tone::flat(self.body)
            .with_pattern(Pattern::Mottled {
                seed: self.dirt_seed,
                scale: 0.6,
                amp: 5.0,
            })
            .with_grad(-30.0 / (h * at.ppm).max(1.0), at.foot.y - h * at.ppm);
        let dark = Tone::flat(self.body * 0.45);
        let belt = 0.8 + (h - 1.45).max(0.0) * 0.3;
        out.push(poly(
            &[
                p(-0.5, 0.24),
                p(0.49, 0.24),
                p(0.5, 0.55),
                p(0.47, belt - 0.05),
                p(-0.48, belt),
                p(-0.5, 0.62),
            ],
            body,
        ));
        let (cabin, glass): ([Pt; 4], [Pt; 4]) = match self.kind {
            CarKind::Saloon => (
                [
                    p(-0.36, belt),
                    p(0.24, belt - 0.03),
                    p(0.06, h),
                    p(-0.25, h),
                ],
                [
                    p(-0.33, belt + 0.06),
                    p(0.2, belt + 0.03),
                    p(0.045, h - 0.07),
                    p(-0.235, h - 0.07),
                ],
            ),
            CarKind::Hatchback => (
                [
                    p(-0.49, belt),
                    p(0.24, belt - 0.03),
                    p(0.06, h),
                    p(-0.44, h),
                ],
                [
                    p(-0.46, belt + 0.06),
                    p(0.2, belt + 0.03),
                    p(0.045, h - 0.07),
                    p(-0.42, h - 0.07),
                ],
            ),
            CarKind::Van => (
                [p(-0.5, belt), p(0.32, belt - 0.03), p(0.2, h), p(-0.5, h)],
                [
                    p(-0.47, belt + 0.1),
                    p(0.28, belt + 0.05),
                    p(0.19, h - 0.12),
                    p(-0.47, h - 0.12),
                ],
            ),
        };
        out.push(poly(&cabin, body));
        let glass_tone = Tone::flat(self.window)
            .with_pattern(Pattern::Mottled {
                seed: self.dirt_seed ^ 1,
                scale: 0.5,
                amp: 10.0,
            })
            .with_grad(20.0 / (h * at.ppm).max(1.0), at.foot.y - h * at.ppm);
        out.push(poly(&glass, glass_tone));
        if self.driver {
            let seat = if self.kind == CarKind::Van { 0.08 } else { 0.0 };
            out.push(ellipse(
                p(seat, h - 0.32),
                0.1 * at.ppm,
                0.12 * at.ppm,
                Tone::flat(self.window * 0.55),
            ));
        }
        // Pillar between the side windows, shoulder highlight, door seams, bumpers, lights.
        let pillar = if self.kind == CarKind::Van {
            -0.2
        } else {
            -0.07
        };
        out.push(poly(
            &[
                p(pillar, belt),
                p(pillar + 0.03, belt),
                p(pillar + 0.03, h),
                p(pillar, h),
            ],
            body,
        ));
        out.push(poly(
            &[
                p(-0.48, belt - 0.1),
                p(0.46, belt - 0.12),
                p(0.46, belt - 0.07),
                p(-0.48, belt - 0.05),
            ],
            Tone::flat(self.body + 28.0),
        ));
        for x in [pillar, 0.2] {
            out.push(poly(
                &[p(x, 0.3), p(x + 0.006, 0.3), p(x + 0.006, belt), p(x, belt)],
                dark,
            ));
        }
        for (x0, x1) in [(-0.505, -0.42), (0.42, 0.5)] {
            out.push(poly(
                &[p(x0, 0.24), p(x1, 0.24), p(x1, 0.36), p(x0, 0.36)],
                Tone::flat(self.body * 0.6 + 10.0),
            ));
        }
        out.push(poly(
            &[p(0.46, 0.55), p(0.5, 0.55), p(0.49, 0.66), p(0.455, 0.66)],
            Tone::flat(235.0),
        ));
        out.push(poly(
            &[p(-0.5, 0.6), p(-0.47, 0.6), p(-0.47, 0.7), p(-0.5, 0.7)],
            Tone::flat(95.0),
        ));
        // Wheel arches, tyres, rims and a hub that turns.
        for wx in [-0.31, 0.32] {
            let c = p(wx, 0.31);
            let r = 0.31 * at.ppm;
            out.push(ellipse(p(wx, 0.33), r * 1.17, r * 1.12, Tone::flat(18.0)));
            out.push(ellipse(c, r, r, Tone::flat(32.0)));
            out.push(ellipse(c, r * 0.58, r * 0.58, Tone::flat(self.rim)));
            let (s, co) = wheel_turn.sin_cos();
            let spoke = pt(c.x + co * r * 0.3, c.y + s * r * 0.3);
            out.push(ellipse(
                spoke,
                r * 0.14,
                r * 0.14,
                Tone::flat(self.rim * 0.5),
            ));
        }
    }
}

/// A street lamp or sign post: static scenery in front of whatever passes behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    pub height: f32,
    pub tone: f32,
}

impl Pole {
    pub fn prims(&self, at: &Placement, out: &mut Vec<Prim>) {
        let t = Tone::flat(self.tone).with_grad(-0.0, 0.0);
        out.push(poly(
            &[
                at.at(-0.09, 0.0),
                at.at(0.09, 0.0),
                at.at(0.09, 0.5),
                at.at(-0.09, 0.5),
            ],
            Tone::flat(self.tone - 12.0),
        ));
        out.push(capsule(
            at.at(0.0, 0.3),
            at.at(0.0, self.height),
            0.065 * at.ppm,
            t,
        ));
        out.push(capsule(
            at.at(0.0, self.height),
            at.at(0.9, self.height + 0.2),
            0.045 * at.ppm,
            t,
        ));
        out.push(ellipse(
            at.at(0.95, self.height + 0.12),
            0.28 * at.ppm,
            0.1 * at.ppm,
            Tone::flat(self.tone + 30.0),
        ));
    }

    /// Where the lamp's light is, in image pixels.
    pub fn lamp(&self, at: &Placement) -> Pt {
        at.at(0.95, self.height + 0.05)
    }
}

#[cfg(test)]
mod tests {
    use super::super::raster::Sprite;
    use super::*;

    fn place(ppm: f32) -> Placement {
        Placement {
            foot: pt(100.0, 150.0),
            ppm,
            dir: 1.0,
        }
    }

    #[test]
    fn walkers_are_taller_than_wide_through_the_gait() {
        let mut rng = Rng::new(3);
        let mut prims = Vec::new();
        let mut s = Sprite::default();
        for _ in 0..20 {
            let w = Walker::random(&mut rng, None);
            for k in 0..16 {
                prims.clear();
                w.prims(&place(20.0), k as f32 * 0.4, &mut prims);
                s.paint(&prims, pt(100.0, 150.0), 20.0);
                let (sw, sh) = s.extent();
                assert!(sh as f32 > 1.4 * sw as f32, "{sw}x{sh}");
                let expect = w.height * 20.0;
                assert!(
                    (sh as f32 - expect).abs() < 0.08 * expect,
                    "{sh} vs {expect}"
                );
            }
        }
    }

    #[test]
    fn cars_are_wider_than_tall_and_bigger_than_walkers() {
        let mut rng = Rng::new(4);
        let mut prims = Vec::new();
        let mut s = Sprite::default();
        for _ in 0..20 {
            let c = CarLook::random(&mut rng);
            prims.clear();
            c.prims(&place(20.0), 0.0, &mut prims);
            s.paint(&prims, pt(100.0, 150.0), 20.0);
            let (sw, sh) = s.extent();
            assert!(sw as f32 > 1.8 * sh as f32, "{sw}x{sh}");
            let car_area = s.area();
            let w = Walker::random(&mut rng, None);
            prims.clear();
            w.prims(&place(20.0), 1.0, &mut prims);
            s.paint(&prims, pt(100.0, 150.0), 20.0);
            assert!(car_area > 3 * s.area(), "{car_area} vs {}", s.area());
        }
    }
}
