//! MOTChallenge text formats: ground truth and tracker output.
//!
//! Ground truth (MOT17 style, as `vigil synth` writes it):
//! `frame,id,left,top,width,height,flag,class,visibility`, frame 1-based, `flag` 0 marks a
//! don't-care box, class 1 = person, 3 = vehicle.
//! Tracker output (as `vigil replay --mot` writes it):
//! `frame,id,left,top,width,height,conf,class,-1,-1`.

use std::fmt::Write as _;

/// A box in MOTChallenge form: left, top, width, height in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct MotBox {
    pub left: f64,
    pub top: f64,
    pub width: f64,
    pub height: f64,
}

impl MotBox {
    /// Intersection over union (0 when the boxes do not overlap). Computed from the corners,
    /// in the same order of operations as py-motmetrics, so that a pair at the threshold
    /// falls on the same side of it in both.
    pub fn iou(&self, other: &MotBox) -> f64 {
        let (a_min, a_max) = self.corners();
        let (b_min, b_max) = other.corners();
        let ix = (a_max.0.min(b_max.0) - a_min.0.max(b_min.0)).max(0.0);
        let iy = (a_max.1.min(b_max.1) - a_min.1.max(b_min.1)).max(0.0);
        let inter = ix * iy;
        if inter == 0.0 {
            return 0.0;
        }
        let area =
            |min: (f64, f64), max: (f64, f64)| (max.0 - min.0).max(0.0) * (max.1 - min.1).max(0.0);
        inter / (area(a_min, a_max) + area(b_min, b_max) - inter)
    }

    /// Top-left and bottom-right corners.
    fn corners(&self) -> ((f64, f64), (f64, f64)) {
        (
            (self.left, self.top),
            (self.left + self.width, self.top + self.height),
        )
    }
}

/// MOT class numbers vigil uses.
pub const CLASS_PERSON: u32 = 1;
pub const CLASS_VEHICLE: u32 = 3;

/// One ground-truth row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtRow {
    /// 1-based frame number.
    pub frame: u64,
    pub id: u64,
    pub bbox: MotBox,
    /// 0 marks a don't-care box.
    pub flag: u32,
    pub class: u32,
    /// Visible share of the object (0-1).
    pub visibility: f64,
}

/// One tracker output row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredRow {
    /// 1-based frame number.
    pub frame: u64,
    pub id: u64,
    pub bbox: MotBox,
    pub conf: f64,
    pub class: u32,
}

impl PredRow {
    /// The row for a target the core reported on 1-based `frame`.
    pub fn from_target(frame: u64, t: &crate::core::Target) -> Self {
        PredRow {
            frame,
            id: t.id,
            bbox: MotBox {
                left: f64::from(t.bbox.left),
                top: f64::from(t.bbox.top),
                width: f64::from(t.bbox.width),
                height: f64::from(t.bbox.height),
            },
            conf: f64::from(t.confidence),
            class: t.class.mot_class(),
        }
    }
}

/// A malformed line, named by file and line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {message}")]
pub struct MotError {
    pub file: String,
    pub line: usize,
    pub message: String,
}

fn fields<'a>(
    text: &'a str,
    file: &str,
    lineno: usize,
    min: usize,
) -> Result<Vec<&'a str>, MotError> {
    // Commas, as MOTChallenge writes; some tools separate by spaces or tabs instead.
    let f: Vec<&str> = if text.contains(',') {
        text.split(',').map(str::trim).collect()
    } else {
        text.split_whitespace().collect()
    };
    if f.len() < min {
        return Err(MotError {
            file: file.to_string(),
            line: lineno,
            message: format!("expected at least {min} fields, found {}", f.len()),
        });
    }
    Ok(f)
}

fn num<T: std::str::FromStr>(
    f: &[&str],
    i: usize,
    what: &str,
    file: &str,
    lineno: usize,
) -> Result<T, MotError> {
    f[i].parse::<T>().map_err(|_| MotError {
        file: file.to_string(),
        line: lineno,
        message: format!("field {} ({what}) is not a number: {:?}", i + 1, f[i]),
    })
}

/// Integers in MOT files are sometimes written as floats (`1.0`); accept both.
fn int(f: &[&str], i: usize, what: &str, file: &str, lineno: usize) -> Result<u64, MotError> {
    let v: f64 = num(f, i, what, file, lineno)?;
    if v < 0.0 || v.fract() != 0.0 {
        return Err(MotError {
            file: file.to_string(),
            line: lineno,
            message: format!(
                "field {} ({what}) is not a non-negative integer: {:?}",
                i + 1,
                f[i]
            ),
        });
    }
    Ok(v as u64)
}

/// A finite coordinate (Rust parses `nan` and `inf` as numbers; a box cannot use them).
fn coord(f: &[&str], i: usize, what: &str, file: &str, lineno: usize) -> Result<f64, MotError> {
    let v: f64 = num(f, i, what, file, lineno)?;
    if !v.is_finite() {
        return Err(MotError {
            file: file.to_string(),
            line: lineno,
            message: format!(
                "field {} ({what}) is not a finite number: {:?}",
                i + 1,
                f[i]
            ),
        });
    }
    Ok(v)
}

fn parse_box(f: &[&str], file: &str, lineno: usize) -> Result<MotBox, MotError> {
    let b = MotBox {
        left: coord(f, 2, "left", file, lineno)?,
        top: coord(f, 3, "top", file, lineno)?,
        width: coord(f, 4, "width", file, lineno)?,
        height: coord(f, 5, "height", file, lineno)?,
    };
    if b.width < 0.0 || b.height < 0.0 {
        return Err(MotError {
            file: file.to_string(),
            line: lineno,
            message: format!("box has a negative size ({} x {})", b.width, b.height),
        });
    }
    Ok(b)
}

/// A frame lists each id once (MOTChallenge's devkit rejects duplicates too).
fn check_unique(file: &str, rows: impl Iterator<Item = (usize, u64, u64)>) -> Result<(), MotError> {
    let mut first_line = std::collections::HashMap::new();
    for (line, frame, id) in rows {
        if let Some(first) = first_line.insert((frame, id), line) {
            return Err(MotError {
                file: file.to_string(),
                line,
                message: format!("id {id} appears twice in frame {frame} (first on line {first})"),
            });
        }
    }
    Ok(())
}

fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

/// A class number; `-1` (MOT15 and most tracker output: "no class") reads as 0, unknown.
fn class(f: &[&str], i: usize, file: &str, lineno: usize) -> Result<u32, MotError> {
    let v: f64 = num(f, i, "class", file, lineno)?;
    if v < 0.0 {
        return Ok(0);
    }
    small_int(f, i, "class", file, lineno)
}

fn small_int(f: &[&str], i: usize, what: &str, file: &str, lineno: usize) -> Result<u32, MotError> {
    u32::try_from(int(f, i, what, file, lineno)?).map_err(|_| MotError {
        file: file.to_string(),
        line: lineno,
        message: format!("field {} ({what}) is out of range: {:?}", i + 1, f[i]),
    })
}

/// Parses ground truth. Missing `flag`, `class` or `visibility` columns default to 1, 1, 1;
/// a class of `-1` reads as 0 (unknown), a negative visibility as 1 (MOT15's unused `-1`).
pub fn parse_gt(text: &str, file: &str) -> Result<Vec<GtRow>, MotError> {
    let rows = lines(text)
        .map(|(n, l)| {
            let f = fields(l, file, n, 6)?;
            let row = GtRow {
                frame: int(&f, 0, "frame", file, n)?,
                id: int(&f, 1, "id", file, n)?,
                bbox: parse_box(&f, file, n)?,
                flag: if f.len() > 6 {
                    small_int(&f, 6, "flag", file, n)?
                } else {
                    1
                },
                class: if f.len() > 7 {
                    class(&f, 7, file, n)?
                } else {
                    CLASS_PERSON
                },
                // MOT15 files write -1 in the columns they do not use; a negative
                // visibility is unknown, read as fully visible as a missing one is.
                visibility: if f.len() > 8 {
                    let v = num(&f, 8, "visibility", file, n)?;
                    if v < 0.0 { 1.0 } else { v }
                } else {
                    1.0
                },
            };
            Ok((n, row))
        })
        .collect::<Result<Vec<_>, MotError>>()?;
    check_unique(file, rows.iter().map(|(n, r)| (*n, r.frame, r.id)))?;
    Ok(rows.into_iter().map(|(_, r)| r).collect())
}

/// Parses tracker output. A missing class column, or `-1`, reads as 0 (unknown).
pub fn parse_pred(text: &str, file: &str) -> Result<Vec<PredRow>, MotError> {
    let rows = lines(text)
        .map(|(n, l)| {
            let f = fields(l, file, n, 6)?;
            let row = PredRow {
                frame: int(&f, 0, "frame", file, n)?,
                id: int(&f, 1, "id", file, n)?,
                bbox: parse_box(&f, file, n)?,
                conf: if f.len() > 6 {
                    num(&f, 6, "conf", file, n)?
                } else {
                    1.0
                },
                class: if f.len() > 7 {
                    class(&f, 7, file, n)?
                } else {
                    0
                },
            };
            Ok((n, row))
        })
        .collect::<Result<Vec<_>, MotError>>()?;
    check_unique(file, rows.iter().map(|(n, r)| (*n, r.frame, r.id)))?;
    Ok(rows.into_iter().map(|(_, r)| r).collect())
}

/// Appends a ground-truth row (newline included).
pub fn write_gt_row(out: &mut String, r: &GtRow) {
    let b = &r.bbox;
    let _ = writeln!(
        out,
        "{},{},{},{},{},{},{},{},{:.3}",
        r.frame, r.id, b.left, b.top, b.width, b.height, r.flag, r.class, r.visibility
    );
}

/// Appends a tracker output row (newline included).
/// Appends one row per target reported on 1-based `frame` (what `vigil replay --mot` and
/// `vigil run --mot` write).
pub fn push_target_rows(out: &mut String, frame: u64, targets: &[crate::core::Target]) {
    for t in targets {
        write_pred_row(out, &PredRow::from_target(frame, t));
    }
}

pub fn write_pred_row(out: &mut String, r: &PredRow) {
    let b = &r.bbox;
    let _ = writeln!(
        out,
        "{},{},{},{},{},{},{:.3},{},-1,-1",
        r.frame, r.id, b.left, b.top, b.width, b.height, r.conf, r.class
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gt_round_trip() {
        let row = GtRow {
            frame: 3,
            id: 7,
            bbox: MotBox {
                left: 10.0,
                top: 20.0,
                width: 5.0,
                height: 12.0,
            },
            flag: 1,
            class: CLASS_VEHICLE,
            visibility: 0.5,
        };
        let mut s = String::new();
        write_gt_row(&mut s, &row);
        assert_eq!(s, "3,7,10,20,5,12,1,3,0.500\n");
        assert_eq!(parse_gt(&s, "gt.txt").unwrap(), vec![row]);
    }

    #[test]
    fn bad_line_names_file_and_line() {
        let err = parse_gt("1,1,0,0,4,4,1,1,1\n2,x,0,0,4,4\n", "gt.txt").unwrap_err();
        assert_eq!(err.line, 2);
        assert!(
            err.to_string().starts_with("gt.txt:2: field 2 (id)"),
            "{err}"
        );
        assert!(
            parse_pred("1,2,3\n", "p.txt")
                .unwrap_err()
                .to_string()
                .contains("p.txt:1")
        );
    }

    #[test]
    fn mot15_and_tracker_conventions() {
        // MOT15 ground truth: conf 1 as the flag, class -1; floats for integers.
        let g = parse_gt("1.0,2,10.5,20,5,12,1,-1,-1\n", "gt.txt").unwrap();
        assert_eq!((g[0].frame, g[0].id, g[0].flag, g[0].class), (1, 2, 1, 0));
        assert_eq!(g[0].bbox.left, 10.5);
        // Its unused ninth column, -1, is no visibility: the object counts as visible
        // (`vigil train` takes samples only from visible objects).
        assert_eq!(g[0].visibility, 1.0);
        let g = parse_gt("1,2,10,20,5,12,1,3,0.25\n", "gt.txt").unwrap();
        assert_eq!(g[0].visibility, 0.25);
        let p = parse_pred("3,4,1,2,3,4,0.9,-1,-1,-1\n3,5,1,2,3,4\n", "p.txt").unwrap();
        assert_eq!((p[0].class, p[0].conf, p[1].class), (0, 0.9, 0));
        let e = parse_gt("1,1,0,0,4,4,1,1.5\n", "gt.txt").unwrap_err();
        assert!(
            e.message
                .contains("field 8 (class) is not a non-negative integer"),
            "{e}"
        );
        let e = parse_gt("1,1,0,0,4,4,99999999999\n", "gt.txt").unwrap_err();
        assert!(e.message.contains("field 7 (flag) is out of range"), "{e}");
    }

    #[test]
    fn whitespace_separated_lines() {
        let p = parse_pred(
            "1 7 10 20 5 12 0.5 3 -1 -1\r\n2\t7\t11\t20\t5\t12\n",
            "p.txt",
        )
        .unwrap();
        assert_eq!(
            (p[0].id, p[0].bbox.top, p[0].class),
            (7, 20.0, CLASS_VEHICLE)
        );
        assert_eq!((p[1].frame, p[1].bbox.left), (2, 11.0));
    }

    #[test]
    fn bad_boxes_and_duplicates() {
        let e = parse_pred("1,1,0,0,-4,4\n", "p.txt").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("p.txt:1: box has a negative size"),
            "{e}"
        );
        let e = parse_pred("1,1,inf,0,4,4\n", "p.txt").unwrap_err();
        assert!(
            e.to_string()
                .contains("field 3 (left) is not a finite number"),
            "{e}"
        );
        let e = parse_pred(
            "# comment\n1,1,0,0,4,4\n2,1,0,0,4,4\n1,1,9,9,4,4\n",
            "p.txt",
        )
        .unwrap_err();
        assert_eq!(e.line, 4);
        assert!(e.message.contains("first on line 2"), "{e}");
    }

    #[test]
    fn iou_of_boxes() {
        let a = MotBox {
            left: 0.0,
            top: 0.0,
            width: 10.0,
            height: 10.0,
        };
        let b = MotBox {
            left: 5.0,
            top: 0.0,
            width: 10.0,
            height: 10.0,
        };
        assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
        assert_eq!(a.iou(&MotBox { left: 20.0, ..a }), 0.0);
        assert_eq!(a.iou(&a), 1.0);
    }
}
