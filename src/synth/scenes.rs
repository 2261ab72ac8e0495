//! The scenes: for each name, what the view is, who moves where and when, and how the
//! light and the camera behave. Every random choice comes from the seed, so seeds vary
//! positions, speeds, timings and looks while a scene keeps its character.

use super::actors::{CarLook, Pole, Walker};
use super::background::{Layout, Prop};
use super::clutter::{Crown, Flicker};
use super::raster::{Pt, pt};
use super::rng::Rng;
use super::sensor::{Lighting, Sensor};

/// A scene's name and what it tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SceneInfo {
    pub name: &'static str,
    pub description: &'static str,
    /// Nominal length in seconds.
    pub seconds: u32,
}

/// Every scene, in the order `vigil synth --list` prints them.
pub const SCENES: &[SceneInfo] = &[
    SceneInfo {
        name: "pedestrian-crossing",
        description: "one pedestrian walks across the view, sometimes over the zebra crossing",
        seconds: 15,
    },
    SceneInfo {
        name: "car-crossing",
        description: "one car drives across the view in one of two lanes",
        seconds: 10,
    },
    SceneInfo {
        name: "mixed-traffic",
        description: "several cars and pedestrians, both directions, different speeds",
        seconds: 30,
    },
    SceneInfo {
        name: "car-stops",
        description: "a car stops at the crossing for a few seconds while a pedestrian crosses, then drives on",
        seconds: 20,
    },
    SceneInfo {
        name: "pedestrians-occlusion",
        description: "two pedestrians cross each other, the nearer one hiding the other",
        seconds: 15,
    },
    SceneInfo {
        name: "behind-pole",
        description: "a pedestrian walks behind a lamp post and a parked car",
        seconds: 15,
    },
    SceneInfo {
        name: "group",
        description: "three or four pedestrians walking close together",
        seconds: 15,
    },
    SceneInfo {
        name: "clutter",
        description: "a tree swaying in the wind, a flickering lamp, noise: no targets at all",
        seconds: 20,
    },
    SceneInfo {
        name: "illumination-drift",
        description: "the light slowly fades or brightens while a pedestrian walks by",
        seconds: 30,
    },
    SceneInfo {
        name: "distant-targets",
        description: "small cars and pedestrians far away over a road and a car park",
        seconds: 20,
    },
    SceneInfo {
        name: "light-switch",
        description: "the whole frame brightens at once while a pedestrian walks by",
        seconds: 15,
    },
];

/// How a segment of a path is travelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ease {
    Linear,
    /// Slowing to a stop at the segment's end.
    Decelerate,
    /// Starting from rest.
    Accelerate,
}

/// A point of a path: at `t` seconds the object's foot is at `p`; `ease` is how the
/// segment that ends here is travelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    pub t: f32,
    pub p: Pt,
    pub ease: Ease,
}

/// Where an object is over time: absent before the first key and after the last.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Path {
    pub keys: Vec<Key>,
}

impl Path {
    fn start(t: f32, p: Pt) -> Self {
        Path {
            keys: vec![Key {
                t,
                p,
                ease: Ease::Linear,
            }],
        }
    }

    fn to(mut self, t: f32, p: Pt, ease: Ease) -> Self {
        self.keys.push(Key { t, p, ease });
        self
    }

    fn last(&self) -> Key {
        *self.keys.last().expect("a path has a start")
    }

    /// The foot point at `t`, or `None` when the object is not in the scene.
    pub fn at(&self, t: f32) -> Option<Pt> {
        let first = self.keys.first()?;
        if t < first.t || t > self.last().t {
            return None;
        }
        let i = self.keys.iter().position(|k| k.t >= t)?;
        if i == 0 {
            return Some(first.p);
        }
        let (a, b) = (self.keys[i - 1], self.keys[i]);
        let u = ((t - a.t) / (b.t - a.t).max(1e-6)).clamp(0.0, 1.0);
        let u = match b.ease {
            Ease::Linear => u,
            Ease::Decelerate => 1.0 - (1.0 - u) * (1.0 - u),
            Ease::Accelerate => u * u,
        };
        Some(pt(a.p.x + (b.p.x - a.p.x) * u, a.p.y + (b.p.y - a.p.y) * u))
    }
}

/// What an actor looks like.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    Walker(Walker),
    Car(CarLook),
}

/// A moving object with ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorDef {
    pub id: u64,
    pub body: Body,
    /// +1 facing right, -1 facing left.
    pub dir: f32,
    pub path: Path,
}

/// Everything needed to render a scene.
pub struct SceneDef {
    pub layout: Layout,
    pub props: Vec<Prop>,
    pub actors: Vec<ActorDef>,
    pub crowns: Vec<Crown>,
    pub flickers: Vec<Flicker>,
    pub lighting: Lighting,
    pub sensor: Sensor,
}

/// The scene `name` for `seed` at `width` x `height`, or `None` for an unknown name.
pub fn build(name: &str, seed: u64, width: usize, height: usize) -> Option<SceneDef> {
    let index = SCENES.iter().position(|s| s.name == name)?;
    let mut rng = Rng::derive(seed, index as u64 + 1);
    let distant = name == "distant-targets";
    let layout = if distant {
        Layout::distant(width, height, &mut rng)
    } else {
        let crossing = name == "car-stops" || rng.chance(0.4);
        Layout::street(width, height, &mut rng, crossing)
    };
    let mut b = Builder {
        def: SceneDef {
            layout,
            props: Vec::new(),
            actors: Vec::new(),
            crowns: Vec::new(),
            flickers: Vec::new(),
            lighting: Lighting::Constant(rng.range(0.92, 1.05)),
            sensor: Sensor {
                noise: rng.range(0.8, 1.3),
                block_step: None,
            },
        },
        rng,
    };
    if !distant {
        b.street_furniture();
    }
    match name {
        "pedestrian-crossing" => b.pedestrian_crossing(),
        "car-crossing" => b.car_crossing(),
        "mixed-traffic" => b.mixed_traffic(),
        "car-stops" => b.car_stops(),
        "pedestrians-occlusion" => b.pedestrians_occlusion(),
        "behind-pole" => b.behind_pole(),
        "group" => b.group(),
        "clutter" => b.clutter(),
        "illumination-drift" => b.illumination_drift(),
        "distant-targets" => b.distant_targets(),
        "light-switch" => b.light_switch(),
        _ => return None,
    }
    Some(b.def)
}

struct Builder {
    def: SceneDef,
    rng: Rng,
}

/// Which pavement a pedestrian uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Far,
    Near,
}

impl Builder {
    fn width(&self) -> f32 {
        self.def.layout.width as f32
    }

    fn ppm(&self, y: f32) -> f32 {
        self.def.layout.camera.ppm(y)
    }

    fn next_id(&self) -> u64 {
        self.def.actors.len() as u64 + 1
    }

    fn walk_row(&mut self, side: Side) -> f32 {
        let (lo, hi) = match side {
            Side::Far => self.def.layout.far_walk,
            Side::Near => self.def.layout.near_walk,
        };
        self.rng.range(lo, hi)
    }

    fn any_side(&mut self) -> Side {
        if self.rng.chance(0.5) {
            Side::Far
        } else {
            Side::Near
        }
    }

    fn walker(&mut self) -> Walker {
        let blend = self
            .rng
            .chance(0.25)
            .then_some(self.def.layout.pavement_grey);
        Walker::random(&mut self.rng, blend)
    }

    /// The x where an object of half-width `half` metres at row `y` is just off-screen
    /// on the side it enters from (`dir` +1 enters on the left).
    fn off_screen(&self, y: f32, half: f32, dir: f32, entering: bool) -> f32 {
        let m = half * self.ppm(y) + 2.0;
        if (dir > 0.0) == entering {
            -m
        } else {
            self.width() + m
        }
    }

    /// A pedestrian walking straight across at row `y`, entering at `t0`.
    fn walk_across(&mut self, y: f32, dir: f32, t0: f32, speed: f32) -> ActorDef {
        let body = Body::Walker(self.walker());
        self.across(body, 0.6, y, dir, t0, speed)
    }

    /// A pedestrian that reaches column `x` at time `t` walking at `speed` along row `y`.
    fn walk_meeting(&mut self, y: f32, dir: f32, x: f32, t: f32, speed: f32) -> ActorDef {
        let x0 = self.off_screen(y, 0.6, dir, true);
        let t0 = t - (x - x0).abs() / (speed * self.ppm(y));
        self.walk_across(y, dir, t0, speed)
    }

    /// A car driving through in `lane` (the far lane goes left, the near lane right).
    fn car_across(&mut self, lane: usize, t0: f32, speed: f32) -> ActorDef {
        let look = CarLook::random(&mut self.rng);
        let y = self.def.layout.lanes[lane];
        let dir = if lane == 0 { -1.0 } else { 1.0 };
        let half = look.length * 0.55;
        self.across(Body::Car(look), half, y, dir, t0, speed)
    }

    /// `body` (`half` metres wide each side) crossing the whole view along row `y` at
    /// `speed` metres per second, entering at `t0`.
    fn across(&mut self, body: Body, half: f32, y: f32, dir: f32, t0: f32, speed: f32) -> ActorDef {
        let (x0, x1) = (
            self.off_screen(y, half, dir, true),
            self.off_screen(y, half, dir, false),
        );
        let secs = (x1 - x0).abs() / (speed * self.ppm(y));
        ActorDef {
            id: self.next_id(),
            body,
            dir,
            path: Path::start(t0, pt(x0, y)).to(t0 + secs, pt(x1, y), Ease::Linear),
        }
    }

    fn push(&mut self, a: ActorDef) {
        self.def.actors.push(a);
    }

    fn pole_at(&mut self, x: f32, y: f32) {
        let pole = Pole {
            height: self.rng.range(4.5, 6.0),
            tone: self.rng.range(50.0, 90.0),
        };
        self.def.props.push(Prop::Pole {
            foot_x: x,
            foot_y: y,
            pole,
        });
    }

    /// Bins and bollards along the near kerb: static, so background, but in front of
    /// the near lane's wheels.
    fn street_furniture(&mut self) {
        let l = &self.def.layout;
        let y = l.near_kerb() + 0.4 * (l.near_walk.0 - l.near_kerb());
        let n = self.rng.int(0, 3);
        for _ in 0..n {
            let foot_x = self.width() * self.rng.range(0.05, 0.95);
            let tone = self.rng.range(35.0, 120.0);
            let bollard = self.rng.chance(0.5);
            self.def.props.push(Prop::Bin {
                foot_x,
                foot_y: y,
                tone,
                bollard,
            });
        }
    }

    fn pedestrian_crossing(&mut self) {
        let dir = self.rng.sign();
        let speed = self.rng.range(1.1, 1.6);
        let t0 = self.rng.range(0.3, 2.0);
        let crossing = self.rng.chance(0.5);
        if !crossing {
            let side = self.any_side();
            let y = self.walk_row(side);
            let a = self.walk_across(y, dir, t0, speed);
            return self.push(a);
        }
        // Along the far pavement, diagonally over the road, along the near pavement.
        let body = self.walker();
        let l = &self.def.layout;
        let (yf, yn) = (
            l.far_walk.1,
            l.near_walk.0 + 0.2 * (l.near_walk.1 - l.near_walk.0),
        );
        let x0 = self.off_screen(yf, 0.6, dir, true);
        let xa = self.width() * self.rng.range(0.3, 0.45);
        let xa = if dir > 0.0 { xa } else { self.width() - xa };
        let xb = xa + dir * self.width() * 0.25;
        let x1 = self.off_screen(yn, 0.6, dir, false);
        let (pf, pn) = (self.ppm(yf), self.ppm(yn));
        let t1 = t0 + (xa - x0).abs() / (speed * pf);
        let cross_m = ((xb - xa).abs() / (0.5 * (pf + pn))).hypot(8.0);
        let t2 = t1 + cross_m / speed;
        let t3 = t2 + (x1 - xb).abs() / (speed * pn);
        let path = Path::start(t0, pt(x0, yf))
            .to(t1, pt(xa, yf), Ease::Linear)
            .to(t2, pt(xb, yn), Ease::Linear)
            .to(t3, pt(x1, yn), Ease::Linear);
        let id = self.next_id();
        self.push(ActorDef {
            id,
            body: Body::Walker(body),
            dir,
            path,
        });
    }

    fn car_crossing(&mut self) {
        let lane = self.rng.int(0, 1) as usize;
        let t0 = self.rng.range(0.5, 3.0);
        let speed = self.rng.range(5.0, 11.0);
        let a = self.car_across(lane, t0, speed);
        self.push(a);
    }

    fn mixed_traffic(&mut self) {
        self.def.sensor.block_step = Some(self.rng.range(5.0, 9.0));
        if self.rng.chance(0.6) {
            let l = &self.def.layout;
            let (x, y) = (
                self.width() * self.rng.range(0.15, 0.85),
                l.near_walk.0 - 1.0,
            );
            self.pole_at(x, y);
        }
        // Cars: per lane, entries and exits at least 2.5 s apart, so none overtakes.
        for lane in 0..2 {
            let mut t = self.rng.range(0.0, 4.0);
            let mut last_exit = f32::MIN;
            while t < 26.0 {
                let speed = self.rng.range(4.0, 12.0);
                let a = self.car_across(lane, t, speed);
                let exit = a.path.last().t;
                if exit >= last_exit + 2.5 {
                    last_exit = exit;
                    self.push(a);
                }
                t += self.rng.range(3.0, 9.0);
            }
        }
        let n = self.rng.int(5, 7);
        for _ in 0..n {
            self.random_walker((-4.0, 20.0), (0.9, 1.8));
        }
    }

    fn car_stops(&mut self) {
        let lane = self.rng.int(0, 1) as usize;
        let look = CarLook::random(&mut self.rng);
        let l = &self.def.layout;
        let y = l.lanes[lane];
        let (yf, yn) = (l.far_walk.1, l.near_walk.0);
        let zebra = l
            .crossing
            .unwrap_or((0.45 * self.width(), 0.55 * self.width()));
        let dir = if lane == 0 { -1.0 } else { 1.0 };
        let ppm = self.ppm(y);
        let speed = self.rng.range(6.0, 10.0) * ppm;
        let half = look.length * 0.55;
        let x0 = self.off_screen(y, half, dir, true);
        let x1 = self.off_screen(y, half, dir, false);
        // The car stops with its front a metre short of the zebra crossing.
        let stop = if dir > 0.0 {
            zebra.0 - (half + 1.0) * ppm
        } else {
            zebra.1 + (half + 1.0) * ppm
        };
        // Braking over `brake` px from cruising speed takes 2 * brake / speed seconds.
        let brake = 5.0 * ppm;
        let t0 = self.rng.range(0.5, 2.5);
        let t1 = t0 + ((stop - dir * brake) - x0).abs() / speed;
        let t2 = t1 + 2.0 * brake / speed;
        // A pedestrian crosses on the zebra while the car waits; the car drives on a
        // little after the pedestrian has passed its lane.
        let walker = self.walker();
        let wdir = self.rng.sign();
        let wspeed = self.rng.range(1.2, 1.6);
        let xc = 0.5 * (zebra.0 + zebra.1);
        let (xa, xb) = (xc - wdir * 0.4 * ppm, xc + wdir * 0.4 * ppm);
        let ta = t2 + self.rng.range(0.2, 1.0);
        let tb = ta + 9.0 / wspeed;
        let passed = ta + (tb - ta) * ((y + 0.3 * ppm - yf) / (yn - yf)).clamp(0.0, 1.0);
        let t3 = (t2 + self.rng.range(3.0, 5.0)).max(passed + 0.8);
        let t4 = t3 + 2.0 * brake / speed;
        let t5 = t4 + (x1 - (stop + dir * brake)).abs() / speed;
        let path = Path::start(t0, pt(x0, y))
            .to(t1, pt(stop - dir * brake, y), Ease::Linear)
            .to(t2, pt(stop, y), Ease::Decelerate)
            .to(t3, pt(stop, y), Ease::Linear)
            .to(t4, pt(stop + dir * brake, y), Ease::Accelerate)
            .to(t5, pt(x1, y), Ease::Linear);
        let id = self.next_id();
        self.push(ActorDef {
            id,
            body: Body::Car(look),
            dir,
            path,
        });
        let away = xb + wdir * 3.0 * wspeed * self.ppm(yn);
        let path = Path::start(ta, pt(xa, yf))
            .to(tb, pt(xb, yn), Ease::Linear)
            .to(tb + 3.0, pt(away, yn), Ease::Linear);
        let id = self.next_id();
        self.push(ActorDef {
            id,
            body: Body::Walker(walker),
            dir: wdir,
            path,
        });
    }

    fn pedestrians_occlusion(&mut self) {
        let side = self.any_side();
        let (lo, hi) = match side {
            Side::Far => self.def.layout.far_walk,
            Side::Near => self.def.layout.near_walk,
        };
        let (y_far, y_near) = (lo + 0.15 * (hi - lo), lo + 0.85 * (hi - lo));
        let x = self.width() * self.rng.range(0.35, 0.65);
        let t = self.rng.range(5.0, 8.0);
        let dir = self.rng.sign();
        let v = self.rng.range(1.0, 1.5);
        let a = self.walk_meeting(y_far, dir, x, t, v);
        self.push(a);
        let v = self.rng.range(1.0, 1.5);
        let b = self.walk_meeting(y_near, -dir, x, t, v);
        self.push(b);
    }

    fn behind_pole(&mut self) {
        let l = &self.def.layout;
        let (lo, hi) = l.far_walk;
        let parking = l.parking;
        let dir = self.rng.sign();
        let w = self.width();
        let (xp, xc) = if dir > 0.0 {
            (w * self.rng.range(0.25, 0.4), w * self.rng.range(0.6, 0.75))
        } else {
            (w * self.rng.range(0.6, 0.75), w * self.rng.range(0.25, 0.4))
        };
        self.pole_at(xp, hi);
        let look = CarLook {
            driver: false,
            ..CarLook::random(&mut self.rng)
        };
        self.def.props.push(Prop::ParkedCar {
            foot_x: xc,
            foot_y: parking,
            dir: self.rng.sign(),
            look,
        });
        let y = self.rng.range(lo, lo + 0.4 * (hi - lo));
        let t0 = self.rng.range(0.3, 1.5);
        let speed = self.rng.range(1.0, 1.4);
        let a = self.walk_across(y, dir, t0, speed);
        self.push(a);
    }

    fn group(&mut self) {
        let side = self.any_side();
        let (lo, hi) = match side {
            Side::Far => self.def.layout.far_walk,
            Side::Near => self.def.layout.near_walk,
        };
        let dir = self.rng.sign();
        let speed = self.rng.range(1.0, 1.4);
        let t0 = self.rng.range(0.3, 2.0);
        let n = self.rng.int(3, 4);
        for i in 0..n {
            let y = self.rng.range(lo, hi);
            // Spaced 0.4-0.9 m apart along the way, at nearly the same pace.
            let lag = i as f32 * self.rng.range(0.4, 0.9) / speed;
            let v = speed * self.rng.range(0.97, 1.03);
            let a = self.walk_across(y, dir, t0 + lag, v);
            self.push(a);
        }
    }

    fn clutter(&mut self) {
        self.def.sensor.noise = self.rng.range(1.4, 2.0);
        let l = &self.def.layout;
        let h = l.height as f32;
        let w = self.width();
        let y = l.near_walk.0 + 0.3 * (l.near_walk.1 - l.near_walk.0);
        let x = w * self.rng.range(0.2, 0.8);
        let ppm = self.ppm(y);
        let trunk = self.rng.range(2.2, 3.0);
        self.def.props.push(Prop::Trunk {
            foot_x: x,
            foot_y: y,
            height: trunk + 0.5,
        });
        let r = self.rng.range(1.6, 2.2) * ppm;
        let crown = Crown::new(
            &mut self.rng,
            x,
            (y - (trunk + r / ppm * 0.7) * ppm).max(0.15 * h),
            r,
        );
        self.def.crowns.push(crown);
        // A lamp on the far pavement whose light flickers, lighting the facade behind.
        let lx = if x > w / 2.0 { w * 0.25 } else { w * 0.7 };
        let ly = l.far_walk.1;
        let pole = Pole {
            height: 5.0,
            tone: 70.0,
        };
        self.def.props.push(Prop::Pole {
            foot_x: lx,
            foot_y: ly,
            pole,
        });
        let at = super::actors::Placement {
            foot: pt(lx, ly),
            ppm: self.ppm(ly),
            dir: 1.0,
        };
        let lamp = pole.lamp(&at);
        self.def.flickers.push(Flicker {
            x: lamp.x,
            y: lamp.y + 1.0,
            radius: 1.2 * at.ppm,
            strength: 70.0,
            seed: self.rng.next_u64(),
        });
    }

    /// A pedestrian on either pavement, either way, entering within `t0` seconds at a
    /// speed within `speed` metres per second.
    fn random_walker(&mut self, t0: (f32, f32), speed: (f32, f32)) {
        let side = self.any_side();
        let y = self.walk_row(side);
        let dir = self.rng.sign();
        let t0 = self.rng.range(t0.0, t0.1);
        let v = self.rng.range(speed.0, speed.1);
        let a = self.walk_across(y, dir, t0, v);
        self.push(a);
    }

    fn illumination_drift(&mut self) {
        let (from, to) = if self.rng.chance(0.5) {
            (1.05, self.rng.range(0.5, 0.65))
        } else {
            (self.rng.range(0.5, 0.65), 1.05)
        };
        self.def.lighting = Lighting::Drift {
            from,
            to,
            t0: 0.0,
            t1: 30.0,
        };
        self.random_walker((0.3, 2.0), (1.0, 1.5));
        // A second walker later, in the changed light.
        self.random_walker((12.0, 16.0), (1.1, 1.5));
    }

    fn distant_targets(&mut self) {
        self.def.sensor.block_step = Some(self.rng.range(4.0, 7.0));
        for lane in 0..2 {
            let t0 = self.rng.range(0.0, 8.0);
            let v = self.rng.range(6.0, 12.0);
            let a = self.car_across(lane, t0, v);
            self.push(a);
        }
        let n = self.rng.int(3, 4);
        for _ in 0..n {
            self.random_walker((-10.0, 6.0), (1.0, 1.6));
        }
    }

    fn light_switch(&mut self) {
        let at = self.rng.range(5.0, 9.0);
        self.def.lighting = Lighting::Switch {
            from: self.rng.range(0.5, 0.6),
            to: 1.0,
            at,
        };
        // The pedestrian is in view when the light changes.
        let side = self.any_side();
        let y = self.walk_row(side);
        let dir = self.rng.sign();
        let x = self.width() * self.rng.range(0.3, 0.7);
        let v = self.rng.range(1.0, 1.5);
        let a = self.walk_meeting(y, dir, x, at, v);
        self.push(a);
    }
}
