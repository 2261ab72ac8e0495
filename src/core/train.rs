//! Fitting the class models (§3.2) to motion regions that match ground truth, as
//! `vigil train` does, and the area/dispersedness scatter of the paper's Figure 4 as SVG.

use std::fmt::Write as _;

use super::Core;
use super::classifier::{ClassModel, ClassifierModel, Feature, Features, ModelError};
use super::types::TargetClass;
use crate::mot::{CLASS_PERSON, CLASS_VEHICLE, GtRow};

/// One training sample: a motion region's features and the class of the ground-truth
/// object it lies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub class: TargetClass,
    pub features: Features,
}

/// Ground-truth objects at least this visible give samples (an occluded object's region
/// has the shape of neither class).
pub const MIN_VISIBILITY: f64 = 0.8;

/// A region gives a sample only when its box overlaps the object's by at least this IoU
/// (so a fragment or a merged group is not taken for the object).
pub const MIN_IOU: f64 = 0.3;

/// The samples of the core's last frame: each motion region whose centre lies inside
/// exactly one ground-truth box of this frame (`gt`: the frame's rows), that box being a
/// person or vehicle, at least [`MIN_VISIBILITY`] visible, and whose box overlaps the
/// ground truth by IoU >= [`MIN_IOU`]. Regions cut by the image
/// border are skipped.
pub fn collect_samples(
    core: &Core,
    gt: &[GtRow],
    width: usize,
    height: usize,
    out: &mut Vec<Sample>,
) {
    for (r, f, _) in core.regions() {
        if r.x0 == 0 || r.y0 == 0 || r.x1 as usize >= width || r.y1 as usize >= height {
            continue;
        }
        let (cx, cy) = (f64::from(r.x0 + r.x1) / 2.0, f64::from(r.y0 + r.y1) / 2.0);
        let inside: Vec<&GtRow> = gt
            .iter()
            .filter(|g| g.flag != 0)
            .filter(|g| {
                cx >= g.bbox.left
                    && cx < g.bbox.left + g.bbox.width
                    && cy >= g.bbox.top
                    && cy < g.bbox.top + g.bbox.height
            })
            .collect();
        let [g] = inside[..] else { continue };
        let class = match g.class {
            CLASS_PERSON => TargetClass::Human,
            CLASS_VEHICLE => TargetClass::Vehicle,
            _ => continue,
        };
        let rb = crate::mot::MotBox {
            left: f64::from(r.x0),
            top: f64::from(r.y0),
            width: f64::from(r.width()),
            height: f64::from(r.height()),
        };
        if g.visibility >= MIN_VISIBILITY && rb.iou(&g.bbox) >= MIN_IOU {
            out.push(Sample {
                class,
                features: *f,
            });
        }
    }
}

/// Mean and covariance of `features` over the samples of `class`.
pub fn fit_class(
    samples: &[Sample],
    class: TargetClass,
    features: &[Feature],
) -> Option<ClassModel> {
    let xs: Vec<Vec<f64>> = samples
        .iter()
        .filter(|s| s.class == class)
        .map(|s| {
            features
                .iter()
                .map(|f| f64::from(s.features.get(*f)))
                .collect()
        })
        .collect();
    let n = xs.len();
    let d = features.len();
    if n < d + 2 {
        return None;
    }
    let mut mean = vec![0.0; d];
    for x in &xs {
        for k in 0..d {
            mean[k] += x[k] / n as f64;
        }
    }
    let mut cov = vec![vec![0.0; d]; d];
    for x in &xs {
        for r in 0..d {
            for c in 0..d {
                cov[r][c] += (x[r] - mean[r]) * (x[c] - mean[c]) / (n - 1) as f64;
            }
        }
    }
    // A little ridge keeps a degenerate feature (every sample equal) invertible.
    for (k, row) in cov.iter_mut().enumerate() {
        row[k] += 1e-6 * (1.0 + mean[k].abs());
    }
    Some(ClassModel {
        class,
        n: n as u64,
        mean,
        covariance: cov,
    })
}

/// Fits a human and a vehicle model.
pub fn fit(
    samples: &[Sample],
    features: &[Feature],
    reject_distance: f64,
) -> Result<ClassifierModel, ModelError> {
    let mut classes = Vec::new();
    for class in [TargetClass::Human, TargetClass::Vehicle] {
        match fit_class(samples, class, features) {
            Some(m) => classes.push(m),
            None => {
                return Err(ModelError::Invalid(format!(
                    "too few {} samples to fit {} features",
                    class.as_str(),
                    features.len()
                )));
            }
        }
    }
    ClassifierModel::new(features.to_vec(), reject_distance, classes)
}

/// The paper's Figure 4: area (% of frame) against dispersedness, one dot per sample,
/// with each class's 1, 2 and 3 sigma ellipses of a Gaussian fitted to those two features.
pub fn scatter_svg(samples: &[Sample]) -> String {
    let (w, h, pad) = (640.0, 480.0, 50.0);
    let axes = [Feature::Area, Feature::Dispersedness];
    let xmax = samples
        .iter()
        .map(|s| s.features.area)
        .fold(0.1f32, f32::max) as f64
        * 1.05;
    let ymax = samples
        .iter()
        .map(|s| s.features.dispersedness)
        .fold(20.0f32, f32::max) as f64
        * 1.05;
    let sx = |x: f64| pad + x / xmax * (w - 2.0 * pad);
    let sy = |y: f64| h - pad - y / ymax * (h - 2.0 * pad);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<line x1="{pad}" y1="{y0}" x2="{x1}" y2="{y0}" stroke="black"/><line x1="{pad}" y1="{y0}" x2="{pad}" y2="{pad}" stroke="black"/>"#,
        y0 = h - pad,
        x1 = w - pad
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">area (% of frame), 0 to {xmax:.2}</text>"#,
        w / 2.0,
        h - 15.0
    );
    let _ = writeln!(
        s,
        r#"<text x="15" y="{}" transform="rotate(-90 15 {})" text-anchor="middle">dispersedness (perimeter²/area), 0 to {ymax:.0}</text>"#,
        h / 2.0,
        h / 2.0
    );
    for (class, colour) in [
        (TargetClass::Human, "#c0392b"),
        (TargetClass::Vehicle, "#2471a3"),
    ] {
        for p in samples.iter().filter(|p| p.class == class) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="2" fill="{colour}" fill-opacity="0.5"/>"#,
                sx(f64::from(p.features.area)),
                sy(f64::from(p.features.dispersedness))
            );
        }
        if let Some(m) = fit_class(samples, class, &axes) {
            // Ellipse axes from the eigen-decomposition of the 2x2 covariance.
            let (a, b, c) = (m.covariance[0][0], m.covariance[0][1], m.covariance[1][1]);
            let tr = (a + c) / 2.0;
            let det = ((a - c) / 2.0).hypot(b);
            let (l1, l2) = (tr + det, (tr - det).max(0.0));
            let angle = 0.5 * (2.0 * b).atan2(a - c);
            let mut path = String::new();
            for k in 1..=3 {
                let kk = k as f64;
                let _ = write!(path, "M");
                for i in 0..=64 {
                    let t = i as f64 / 64.0 * std::f64::consts::TAU;
                    let (u, v) = (kk * l1.sqrt() * t.cos(), kk * l2.sqrt() * t.sin());
                    let x = m.mean[0] + u * angle.cos() - v * angle.sin();
                    let y = m.mean[1] + u * angle.sin() + v * angle.cos();
                    let _ = write!(
                        path,
                        "{}{:.1},{:.1}",
                        if i == 0 { "" } else { " L" },
                        sx(x),
                        sy(y)
                    );
                }
            }
            let _ = writeln!(s, r#"<path d="{path}" fill="none" stroke="{colour}"/>"#);
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" fill="{colour}">{} (n = {})</text>"#,
                w - pad - 120.0,
                pad + if class == TargetClass::Human {
                    0.0
                } else {
                    16.0
                },
                class.as_str(),
                m.n
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(class: TargetClass, area: f32, d: f32) -> Sample {
        Sample {
            class,
            features: Features {
                area,
                dispersedness: d,
                ..Features::default()
            },
        }
    }

    #[test]
    fn fit_gives_mean_and_covariance() {
        let s: Vec<Sample> = [(1.0, 10.0), (2.0, 14.0), (3.0, 12.0), (2.0, 12.0)]
            .iter()
            .map(|&(a, d)| sample(TargetClass::Human, a, d))
            .chain(
                [(5.0, 1.0), (6.0, 2.0), (7.0, 1.5), (6.0, 3.0)]
                    .iter()
                    .map(|&(a, d)| sample(TargetClass::Vehicle, a, d)),
            )
            .collect();
        let m = fit(&s, &[Feature::Area, Feature::Dispersedness], 3.0).unwrap();
        let h = &m.classes[0];
        assert_eq!(h.n, 4);
        assert!((h.mean[0] - 2.0).abs() < 1e-9 && (h.mean[1] - 12.0).abs() < 1e-9);
        // var(area) = (1 + 0 + 1 + 0) / 3
        assert!((h.covariance[0][0] - 2.0 / 3.0).abs() < 1e-5);
        assert!((h.covariance[0][1] - 2.0 / 3.0).abs() < 1e-9);
        assert!(fit(&s[..4], &[Feature::Area], 3.0).is_err(), "no vehicles");
        let svg = scatter_svg(&s);
        assert!(svg.starts_with("<svg") && svg.contains("human (n = 4)"));
    }
}
