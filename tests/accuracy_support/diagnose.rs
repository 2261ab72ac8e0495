//! Where a scene's misses and false boxes come from: per scene, the CLEAR MOT counts, the
//! misses split into "not reported yet" (before the first frame the object is matched at
//! IoU 0.5), "gap" (no box overlaps it later), "small" and "large" (a box overlaps it at
//! IoU under 0.5, smaller or larger than the truth), and the false boxes into those that
//! overlap an object and those on nothing (ghosts, clutter); last, the misses of objects
//! under half visible (at the image border or behind another). "In view" counts the misses
//! before the first match of objects at least half visible, whatever the overlap: the
//! delay of classification and promotion. Matching is greedy per frame, so the split is
//! approximate; the totals are `vigil::eval`'s.
//!
//! `VIGIL_SEEDS` (default 101,102,103), `VIGIL_SCENES` (default all), `VIGIL_EARLY=1` (each
//! object's first frame and first matched frame, first seed), `VIGIL_DELAY=1` (every
//! object's first frame, first frame at least half visible and first matched frame, all
//! seeds), `VIGIL_VERBOSE=1`
//! (each miss of the first seed), `VIGIL_CLASSES=1` (matched predicted ids and classes per
//! object) and `VIGIL_NOSHADOW=1` (render without contact shadows). `VIGIL_SET` sets any
//! key of the core's config: `VIGIL_SET='tracking.alpha=0.3;
//! classify.gate=0.1'` (TOML values, `;` between keys; `mode='paper'` runs paper mode with
//! the paper's model).

use std::collections::BTreeMap;

use vigil::core::{ClassifierModel, CoreConfig};
use vigil::synth::RenderOptions;

use super::{SCENES, SceneRun, run_scene_with};

pub fn diagnose() {
    let seeds: Vec<u64> = std::env::var("VIGIL_SEEDS")
        .unwrap_or("101,102,103".into())
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let only = std::env::var("VIGIL_SCENES").ok();
    let verbose = std::env::var("VIGIL_VERBOSE").is_ok();
    let mut sum_mota = 0.0;
    let mut sum_idf1 = 0.0;
    let mut n = 0.0;
    for scene in SCENES {
        if let Some(o) = &only {
            if !o.split(',').any(|s| s == scene) {
                continue;
            }
        }
        let mut mota = 0.0;
        let mut idf1 = 0.0;
        let mut agg = [0u64; 13];
        for &seed in &seeds {
            let r = run(scene, seed);
            let s = r.counts.summary();
            mota += s.mota / seeds.len() as f64;
            println!(
                "   seed {seed}: MOTA {:.3} person {:.2} vehicle {:.2}",
                s.mota, s.classification.person_accuracy, s.classification.vehicle_accuracy
            );
            idf1 += s.idf1 / seeds.len() as f64;
            agg[0] += r.counts.gt;
            agg[1] += r.counts.fp;
            agg[2] += r.counts.fn_;
            agg[3] += r.counts.idsw;
            agg[11] += r.pred.len() as u64;
            // Greedy per-frame diagnosis.
            let mut by_frame: BTreeMap<u64, (Vec<usize>, Vec<usize>)> = BTreeMap::new();
            for (i, g) in r.gt.iter().enumerate() {
                if g.flag != 0 {
                    by_frame.entry(g.frame).or_default().0.push(i);
                }
            }
            for (i, p) in r.pred.iter().enumerate() {
                by_frame.entry(p.frame).or_default().1.push(i);
            }
            // first frame any prediction overlaps each gt id
            let mut first_pred: BTreeMap<u64, u64> = BTreeMap::new();
            let mut first_gt: BTreeMap<u64, u64> = BTreeMap::new();
            for (f, (gs, ps)) in &by_frame {
                for &gi in gs {
                    let g = &r.gt[gi];
                    first_gt.entry(g.id).or_insert(*f);
                    if ps.iter().any(|&pi| r.pred[pi].bbox.iou(&g.bbox) >= 0.5) {
                        first_pred.entry(g.id).or_insert(*f);
                    }
                }
            }
            for (f, (gs, ps)) in &by_frame {
                // best IoU per gt
                for &gi in gs {
                    let g = &r.gt[gi];
                    let best = ps
                        .iter()
                        .map(|&pi| (r.pred[pi].bbox.iou(&g.bbox), pi))
                        .fold((0.0, usize::MAX), |a, b| if b.0 > a.0 { b } else { a });
                    if best.0 >= 0.5 {
                        continue;
                    }
                    if g.visibility < 0.5 {
                        agg[10] += 1;
                    }
                    let early = first_pred.get(&g.id).is_none_or(|&fp| *f < fp);
                    if early && g.visibility >= 0.5 {
                        agg[12] += 1;
                    }
                    if best.0 == 0.0 {
                        if early {
                            agg[4] += 1; // never seen yet / never
                        } else {
                            agg[5] += 1; // gap later (lost)
                        }
                    } else {
                        let p = &r.pred[best.1];
                        let ra = p.bbox.width * p.bbox.height / (g.bbox.width * g.bbox.height);
                        if ra < 1.0 {
                            agg[6] += 1; // too small
                        } else {
                            agg[7] += 1; // too large
                        }
                        if verbose && seed == seeds[0] {
                            println!(
                                "  f{f} gt{} {:?} pred{} {:?} iou {:.2} vis {:.2}",
                                g.id, g.bbox, p.id, p.bbox, best.0, g.visibility
                            );
                        }
                    }
                }
                for &pi in ps {
                    let p = &r.pred[pi];
                    let best = gs
                        .iter()
                        .map(|&gi| r.gt[gi].bbox.iou(&p.bbox))
                        .fold(0.0, f64::max);
                    if best >= 0.5 {
                        continue;
                    }
                    if best > 0.0 {
                        agg[8] += 1;
                    } else {
                        agg[9] += 1;
                        if verbose && seed == seeds[0] {
                            println!("  f{f} ghost pred{} {:?}", p.id, p.bbox);
                        }
                    }
                }
            }
            if std::env::var("VIGIL_DELAY").is_ok() {
                for (id, &f0) in &first_gt {
                    let inview =
                        r.gt.iter()
                            .filter(|g| g.id == *id && g.flag != 0 && g.visibility >= 0.5)
                            .map(|g| g.frame)
                            .min();
                    let f1 = first_pred.get(id).copied();
                    let class = r.gt.iter().find(|g| g.id == *id).map_or(0, |g| g.class);
                    println!(
                        "delay {scene} {seed} gt{id} c{class} first {f0} inview {inview:?} matched {f1:?}"
                    );
                }
            }
            if std::env::var("VIGIL_EARLY").is_ok() && seed == seeds[0] {
                for (id, &f0) in &first_gt {
                    let f1 = first_pred.get(id).copied();
                    let at = |f: u64| r.gt.iter().find(|g| g.id == *id && g.frame == f);
                    let g0 = at(f0).unwrap();
                    let g1 = f1.and_then(at);
                    println!(
                        "  early gt{id} class {} first f{f0} {:?} vis {:.2} -> matched {:?} {:?}",
                        g0.class,
                        g0.bbox,
                        g0.visibility,
                        f1,
                        g1.map(|g| (g.bbox, g.visibility))
                    );
                }
            }
            if std::env::var("VIGIL_CLASSES").is_ok() {
                let mut votes: BTreeMap<(u64, u32), BTreeMap<(u64, u32), u32>> = BTreeMap::new();
                for g in &r.gt {
                    for p in &r.pred {
                        if p.frame == g.frame && p.bbox.iou(&g.bbox) >= 0.5 {
                            *votes
                                .entry((g.id, g.class))
                                .or_default()
                                .entry((p.id, p.class))
                                .or_default() += 1;
                        }
                    }
                }
                for (k, v) in votes {
                    println!("   seed {seed} gt {k:?} <- {v:?}");
                }
            }
        }
        println!(
            "{scene:22} MOTA {mota:6.3} IDF1 {idf1:.3} | GT {} FP {} FN {} IDSW {} | FN: unseen-early {} (in view {}) gap {} small {} large {} | FP: overlap {} none {} | boxes {} | FN vis<0.5 {}",
            agg[0],
            agg[1],
            agg[2],
            agg[3],
            agg[4],
            agg[12],
            agg[5],
            agg[6],
            agg[7],
            agg[8],
            agg[9],
            agg[11],
            agg[10]
        );
        if scene != "clutter" {
            sum_mota += mota;
            sum_idf1 += idf1;
            n += 1.0;
        }
    }
    println!("mean MOTA {:.3} IDF1 {:.3}", sum_mota / n, sum_idf1 / n);
}

/// The core's config, with the overrides `VIGIL_SET` asks for.
fn config() -> CoreConfig {
    let cfg = CoreConfig::default();
    match std::env::var("VIGIL_SET") {
        Ok(set) => with_keys(&cfg, &set),
        Err(_) => cfg,
    }
}

/// `cfg` with each `section.key=value` of `set` (`;`-separated, TOML values) replaced.
fn with_keys(cfg: &CoreConfig, set: &str) -> CoreConfig {
    let mut table = toml::Value::try_from(cfg).expect("config as TOML");
    for pair in set.split(';').map(str::trim).filter(|p| !p.is_empty()) {
        let (path, value) = pair.split_once('=').expect("VIGIL_SET: section.key=value");
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .expect("VIGIL_SET: a TOML value")["v"]
            .clone();
        let mut at = &mut table;
        for key in path.trim().split('.') {
            at = at
                .get_mut(key)
                .unwrap_or_else(|| panic!("VIGIL_SET: no key {path}"));
        }
        *at = value;
    }
    table.try_into().expect("VIGIL_SET: a valid config")
}

fn run(scene: &str, seed: u64) -> SceneRun {
    let options = RenderOptions {
        shadows: std::env::var("VIGIL_NOSHADOW").is_err(),
        ..RenderOptions::default()
    };
    let config = config();
    let model = ClassifierModel::builtin_for(config.mode);
    run_scene_with(scene, seed, &config, &model, &options)
}
