//! The classification metric ID(x) (§3.2): Mahalanobis distance from a region's features to
//! a Gaussian model per class; a region too far from every class is `other` (clutter).
//!
//! Area depends on the camera, so it is taken as a share of the frame (in percent): a
//! model trained at 320x240 holds at 1920x1080 for the same field of view. `log_area` is its
//! natural logarithm, which suits perspective (a target twice as far is a quarter the area:
//! a multiplicative spread is a Gaussian in the log).

use serde::{Deserialize, Serialize};

use super::regions::Region;
use super::types::TargetClass;

/// A region feature the classifier can use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    /// Region area as a percentage of the frame's area (the paper's axis, made size-free).
    Area,
    /// ln(area percentage).
    LogArea,
    /// Perimeter^2 / area, perimeter as the crack length (pixel edges between the region
    /// and the rest of the image).
    Dispersedness,
    /// Bounding-box height / width: people stand, cars lie.
    Aspect,
}

/// The features of one motion region, all of them, whichever a model uses.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Features {
    pub area: f32,
    pub log_area: f32,
    pub dispersedness: f32,
    pub aspect: f32,
}

impl Features {
    pub fn get(&self, f: Feature) -> f32 {
        match f {
            Feature::Area => self.area,
            Feature::LogArea => self.log_area,
            Feature::Dispersedness => self.dispersedness,
            Feature::Aspect => self.aspect,
        }
    }

    /// Features of a motion region (its area, crack perimeter and bounding box) in a frame
    /// of `frame_pixels`.
    pub fn of_region(r: &Region, frame_pixels: usize) -> Self {
        let area_pct = 100.0 * r.area as f32 / frame_pixels.max(1) as f32;
        let a = r.area.max(1) as f32;
        Features {
            area: area_pct,
            log_area: area_pct.max(1e-6).ln(),
            dispersedness: (r.perimeter as f32).powi(2) / a,
            aspect: r.height() as f32 / r.width().max(1) as f32,
        }
    }
}

/// One class's Gaussian.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassModel {
    /// `human` or `vehicle`.
    pub class: TargetClass,
    /// Training samples the model was fitted to (information only).
    #[serde(default)]
    pub n: u64,
    /// Mean feature vector, in the order of `features`.
    pub mean: Vec<f64>,
    /// Covariance matrix, rows in the order of `features`.
    pub covariance: Vec<Vec<f64>>,
}

/// The classifier's class models (§3.2): data, written by `vigil train`. Deserializing
/// checks the model and computes its inverse covariances (through [`ModelFile`]), so no
/// model is ever used unchecked, whichever way it was read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelFile")]
pub struct ClassifierModel {
    /// The features, in the order of every mean and covariance.
    pub features: Vec<Feature>,
    /// A region whose Mahalanobis distance to every class exceeds this is `other`.
    pub reject_distance: f64,
    #[serde(rename = "class")]
    pub classes: Vec<ClassModel>,
    /// Inverse covariances, computed on load.
    #[serde(skip)]
    inverse: Vec<Vec<f64>>,
}

/// A model as its file has it, before it is checked.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    features: Vec<Feature>,
    reject_distance: f64,
    #[serde(rename = "class")]
    classes: Vec<ClassModel>,
}

impl TryFrom<ModelFile> for ClassifierModel {
    type Error = ModelError;

    fn try_from(f: ModelFile) -> Result<Self, ModelError> {
        ClassifierModel::new(f.features, f.reject_distance, f.classes)
    }
}

/// Why a model is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("{0}")]
    Toml(String),
    #[error("{0}")]
    Invalid(String),
}

const BUILTIN: &str = include_str!("../../config/classifier.toml");
const BUILTIN_PAPER: &str = include_str!("../../config/classifier-paper.toml");

impl ClassifierModel {
    /// The model shipped with vigil for its default mode (`config/classifier.toml`).
    pub fn builtin() -> Self {
        Self::from_toml_str(BUILTIN).expect("config/classifier.toml is valid (tested)")
    }

    /// The paper's two-feature model (area, dispersedness) fitted to paper-mode regions
    /// (`config/classifier-paper.toml`).
    pub fn builtin_paper() -> Self {
        Self::from_toml_str(BUILTIN_PAPER).expect("config/classifier-paper.toml is valid (tested)")
    }

    /// The built-in model of a core mode: paper-mode regions are difference edges,
    /// vigil-mode regions whole objects, so each mode has its own fitted model.
    pub fn builtin_for(mode: super::Mode) -> Self {
        match mode {
            super::Mode::Paper => Self::builtin_paper(),
            super::Mode::Vigil => Self::builtin(),
        }
    }

    /// Parses and checks a model.
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        let f: ModelFile = toml::from_str(text).map_err(|e| ModelError::Toml(e.to_string()))?;
        f.try_into()
    }

    /// A model from parts (used by `vigil train`).
    pub fn new(
        features: Vec<Feature>,
        reject_distance: f64,
        classes: Vec<ClassModel>,
    ) -> Result<Self, ModelError> {
        let mut m = ClassifierModel {
            features,
            reject_distance,
            classes,
            inverse: Vec::new(),
        };
        m.prepare()?;
        Ok(m)
    }

    /// The model as TOML, as `vigil train` writes it.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    fn prepare(&mut self) -> Result<(), ModelError> {
        let d = self.features.len();
        if d == 0 || d > 4 {
            return Err(ModelError::Invalid(format!(
                "features: {d} listed, 1 to 4 expected"
            )));
        }
        if !(self.reject_distance.is_finite() && self.reject_distance > 0.0) {
            return Err(ModelError::Invalid(
                "reject_distance: must be above 0".into(),
            ));
        }
        if self.classes.is_empty() {
            return Err(ModelError::Invalid("no [[class]] given".into()));
        }
        self.inverse.clear();
        for (i, c) in self.classes.iter().enumerate() {
            let at = format!("class[{i}] ({})", c.class.as_str());
            if c.class == TargetClass::Other {
                return Err(ModelError::Invalid(format!(
                    "{at}: `other` is what is left, it has no model"
                )));
            }
            if c.mean.len() != d
                || c.covariance.len() != d
                || c.covariance.iter().any(|r| r.len() != d)
            {
                return Err(ModelError::Invalid(format!(
                    "{at}: mean must have {d} values and covariance be {d}x{d} (one per feature)"
                )));
            }
            let inv = invert(&c.covariance).ok_or_else(|| {
                ModelError::Invalid(format!(
                    "{at}: covariance is singular or not positive definite"
                ))
            })?;
            self.inverse.extend(inv);
        }
        Ok(())
    }

    /// Mahalanobis distance from `x` to class model `i`.
    pub fn distance(&self, i: usize, f: &Features) -> f64 {
        let d = self.features.len();
        let c = &self.classes[i];
        let inv = &self.inverse[i * d..(i + 1) * d];
        let mut diff = [0.0f64; 4];
        for (k, feat) in self.features.iter().enumerate() {
            diff[k] = f64::from(f.get(*feat)) - c.mean[k];
        }
        let mut q = 0.0;
        for r in 0..d {
            for s in 0..d {
                q += diff[r] * inv[r][s] * diff[s];
            }
        }
        q.max(0.0).sqrt()
    }

    /// ID(x): the nearest class by Mahalanobis distance, or `Other` beyond the reject
    /// distance.
    pub fn classify(&self, f: &Features) -> TargetClass {
        let mut best = (f64::INFINITY, TargetClass::Other);
        for i in 0..self.classes.len() {
            let dist = self.distance(i, f);
            if dist < best.0 {
                best = (dist, self.classes[i].class);
            }
        }
        if best.0 > self.reject_distance {
            TargetClass::Other
        } else {
            best.1
        }
    }
}

impl Default for ClassifierModel {
    fn default() -> Self {
        Self::builtin()
    }
}

/// Inverse of a small symmetric positive-definite matrix by Gauss-Jordan elimination;
/// `None` when singular or not positive definite.
fn invert(m: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for col in 0..n {
        let pivot = (col..n).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let p = a[col][col];
        for j in 0..n {
            a[col][j] /= p;
            inv[col][j] /= p;
        }
        for r in 0..n {
            if r != col {
                let f = a[r][col];
                for j in 0..n {
                    a[r][j] -= f * a[col][j];
                    inv[r][j] -= f * inv[col][j];
                }
            }
        }
    }
    // Positive definite: the diagonal of the inverse is positive.
    if (0..n).any(|i| inv[i][i] <= 0.0 || !inv[i][i].is_finite()) {
        return None;
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain serde (as a config section or any other caller would read it) checks the
    /// model too: an unchecked one has no inverse covariances and cannot classify.
    #[test]
    fn deserializing_checks_the_model() {
        let m: ClassifierModel = toml::from_str(BUILTIN).unwrap();
        assert_eq!(m, ClassifierModel::builtin());
        let f = Features {
            area: 400.0,
            log_area: -5.0,
            dispersedness: 20.0,
            aspect: 2.5,
        };
        assert_eq!(m.classify(&f), ClassifierModel::builtin().classify(&f));
        let bad = "features = [\"aspect\"]\nreject_distance = 4.0\n[[class]]\nclass = \"human\"\nmean = [1.0, 2.0]\ncovariance = [[1.0]]\n";
        let e = toml::from_str::<ClassifierModel>(bad).unwrap_err();
        assert!(e.to_string().contains("mean must have 1 values"), "{e}");
    }

    #[test]
    fn builtin_models_load() {
        let m = ClassifierModel::builtin();
        assert!(m.classes.len() >= 2);
        let p = ClassifierModel::builtin_paper();
        assert_eq!(p.features, vec![Feature::Area, Feature::Dispersedness]);
    }

    fn two_class() -> ClassifierModel {
        ClassifierModel::new(
            vec![Feature::Area, Feature::Dispersedness],
            3.0,
            vec![
                ClassModel {
                    class: TargetClass::Human,
                    n: 0,
                    mean: vec![1.0, 60.0],
                    covariance: vec![vec![0.25, 0.0], vec![0.0, 100.0]],
                },
                ClassModel {
                    class: TargetClass::Vehicle,
                    n: 0,
                    mean: vec![5.0, 40.0],
                    covariance: vec![vec![1.0, 0.0], vec![0.0, 64.0]],
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn mahalanobis_distance_and_rejection() {
        let m = two_class();
        let f = |area, dispersedness| Features {
            area,
            dispersedness,
            ..Features::default()
        };
        // (1.5 - 1) / 0.5 = 1 sd in area, (70 - 60) / 10 = 1 sd in dispersedness.
        assert!((m.distance(0, &f(1.5, 70.0)) - 2f64.sqrt()).abs() < 1e-6);
        assert_eq!(m.classify(&f(1.0, 62.0)), TargetClass::Human);
        assert_eq!(m.classify(&f(5.5, 35.0)), TargetClass::Vehicle);
        assert_eq!(m.classify(&f(30.0, 500.0)), TargetClass::Other);
    }

    #[test]
    fn bad_models_are_reported() {
        let e = ClassifierModel::from_toml_str("features = [\"area\"]\nreject_distance = 3\n")
            .unwrap_err();
        assert!(e.to_string().contains("class"), "{e}");
        let text = "features = [\"area\", \"aspect\"]\nreject_distance = 3.0\n\
                    [[class]]\nclass = \"human\"\nmean = [1.0]\ncovariance = [[1.0]]\n";
        let e = ClassifierModel::from_toml_str(text).unwrap_err();
        assert!(e.to_string().contains("class[0] (human)"), "{e}");
        let text = "features = [\"area\"]\nreject_distance = 3.0\n\
                    [[class]]\nclass = \"human\"\nmean = [1.0]\ncovariance = [[0.0]]\n";
        assert!(
            ClassifierModel::from_toml_str(text)
                .unwrap_err()
                .to_string()
                .contains("singular")
        );
        assert!(ClassifierModel::from_toml_str("features = [\"size\"]").is_err());
    }

    #[test]
    fn toml_round_trip() {
        let m = two_class();
        let back = ClassifierModel::from_toml_str(&m.to_toml_string()).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn inverse_is_inverse() {
        let m = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 2.0],
        ];
        let inv = invert(&m).unwrap();
        for (i, row) in m.iter().enumerate() {
            for j in 0..3 {
                let s: f64 = (0..3).map(|k| row[k] * inv[k][j]).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9);
            }
        }
    }
}
