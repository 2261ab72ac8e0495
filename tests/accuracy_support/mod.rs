//! Runs the core over a synthetic scene in-process and scores it with `vigil::eval`.
#![allow(dead_code)]

pub mod diagnose;

use vigil::core::{ClassifierModel, Core, CoreConfig, NoStopwatch};
use vigil::eval::{Counts, EvalOptions, evaluate};
use vigil::mot::{GtRow, PredRow};
use vigil::synth::{RenderOptions, Renderer};

/// What one run gave: the scores, and per frame the reported (id, class) pairs.
pub struct SceneRun {
    pub counts: Counts,
    pub gt: Vec<GtRow>,
    pub pred: Vec<PredRow>,
}

pub fn run_scene(scene: &str, seed: u64, config: &CoreConfig, model: &ClassifierModel) -> SceneRun {
    run_scene_with(scene, seed, config, model, &RenderOptions::default())
}

/// The same, with the synthetic camera's options given.
pub fn run_scene_with(
    scene: &str,
    seed: u64,
    config: &CoreConfig,
    model: &ClassifierModel,
    options: &RenderOptions,
) -> SceneRun {
    let mut renderer = Renderer::new(scene, seed, options).expect("scene renders");
    let mut core = Core::new(config.clone(), model.clone());
    let mut gt = Vec::new();
    let mut pred = Vec::new();
    for i in 0..renderer.frame_count() {
        let (frame, rows) = renderer.render(i).expect("frame renders");
        gt.extend(rows);
        let out = core.process(&frame, &NoStopwatch).expect("core runs");
        for t in &out.targets {
            pred.push(PredRow::from_target(i as u64 + 1, t));
        }
    }
    let counts = evaluate(&gt, &pred, &EvalOptions::default()).expect("evaluates");
    SceneRun { counts, gt, pred }
}

pub const SCENES: [&str; 11] = [
    "pedestrian-crossing",
    "car-crossing",
    "mixed-traffic",
    "car-stops",
    "pedestrians-occlusion",
    "behind-pole",
    "group",
    "clutter",
    "illumination-drift",
    "distant-targets",
    "light-switch",
];
