//! `vigil eval`: scores tracker output (MOTChallenge text) against ground truth.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use vigil::eval::{Counts, EvalOptions, aggregate, evaluate};
use vigil::mot::{parse_gt, parse_pred};

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Ground truth, `frame,id,left,top,width,height,flag,class,visibility` (repeat with
    /// `--pred` to score several sequences and their combined counts).
    #[arg(long, required = true)]
    gt: Vec<PathBuf>,
    /// Tracker output, `frame,id,left,top,width,height,conf,class,-1,-1`, one per `--gt`.
    #[arg(long, required = true)]
    pred: Vec<PathBuf>,
    /// Boxes pair when their IoU is at least this.
    #[arg(long, default_value_t = 0.5)]
    iou: f64,
    /// Print JSON (one object; with several sequences, `sequences` and `combined`).
    #[arg(long)]
    json: bool,
}

pub fn run(args: EvalArgs) -> anyhow::Result<ExitCode> {
    if args.gt.len() != args.pred.len() {
        bail!(
            "give one --pred per --gt ({} ground truth files, {} prediction files)",
            args.gt.len(),
            args.pred.len()
        );
    }
    let options = EvalOptions { iou: args.iou };
    let mut sequences = Vec::new();
    for (gt, pred) in args.gt.iter().zip(&args.pred) {
        sequences.push(score(gt, pred, &options)?);
    }
    if let [one] = sequences.as_slice() {
        print_one(one, args.json)?;
    } else {
        print_many(&args.gt, &args.pred, &sequences, args.json)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn score(gt: &Path, pred: &Path, options: &EvalOptions) -> anyhow::Result<Counts> {
    let read = |p: &Path| {
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))
    };
    let gt_rows = parse_gt(&read(gt)?, &gt.display().to_string())?;
    let pred_rows = parse_pred(&read(pred)?, &pred.display().to_string())?;
    evaluate(&gt_rows, &pred_rows, options)
        .with_context(|| format!("scoring {} against {}", pred.display(), gt.display()))
}

fn print_one(counts: &Counts, json: bool) -> anyhow::Result<()> {
    let summary = counts.summary();
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{summary}");
    }
    Ok(())
}

fn print_many(
    gts: &[PathBuf],
    preds: &[PathBuf],
    sequences: &[Counts],
    json: bool,
) -> anyhow::Result<()> {
    let combined = aggregate(sequences).summary();
    if json {
        let list: Vec<serde_json::Value> = sequences
            .iter()
            .zip(gts.iter().zip(preds))
            .map(|(c, (gt, pred))| {
                serde_json::json!({
                    "gt": gt.display().to_string(),
                    "pred": pred.display().to_string(),
                    "summary": c.summary(),
                })
            })
            .collect();
        let out = serde_json::json!({ "sequences": list, "combined": combined });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{:<40} {:>8} {:>8} {:>6} {:>6} {:>6}",
        "sequence", "MOTA", "IDF1", "IDSW", "FP", "FN"
    );
    for (c, gt) in sequences.iter().zip(gts) {
        let s = c.summary();
        println!(
            "{:<40} {:>8.3} {:>8.3} {:>6} {:>6} {:>6}",
            gt.display().to_string(),
            s.mota,
            s.idf1,
            c.idsw,
            c.fp,
            c.fn_
        );
    }
    println!("\nCombined ({} sequences, counts summed):", sequences.len());
    print!("{combined}");
    Ok(())
}
