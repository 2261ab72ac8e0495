//! YUV4MPEG2 (Y4M): the uncompressed stream format ffmpeg, x264 and most tools speak.
//!
//! vigil reads only the luma plane and skips chroma, so every 8-bit colourspace works:
//! `C420`, `C420jpeg`, `C420paldv`, `C420mpeg2`, `C422`, `C444`, `Cmono` (ffmpeg writes
//! `-pix_fmt gray` as `Cmono` with `XCOLORRANGE=FULL`). Unknown `X` tags are ignored, as the
//! format asks. Every error names the stream, the frame (1-based) and the byte offset.
//!
//! Layout: `YUV4MPEG2 W320 H240 F15:1 Ip A1:1 Cmono\n`, then per frame
//! `FRAME[ params]\n` followed by the planes.

use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use super::{FrameSource, Rational, SourceError, SourceInfo, SourceKind};
use crate::frame::{Frame, FramePool, Timestamp};

const MAGIC: &[u8] = b"YUV4MPEG2";
/// Longest stream or frame header accepted: real ones are under 100 bytes; a limit keeps a
/// file that is not Y4M at all from being read whole in search of a newline.
const MAX_HEADER: usize = 1024;
/// Largest frame side accepted (16K video is 15360 wide).
const MAX_SIDE: usize = 16384;

/// A Y4M error: where it happened and what it was.
#[derive(Debug, thiserror::Error)]
#[error("{stream}: {}byte offset {offset}: {kind}", frame_prefix(*.frame))]
pub struct Y4mError {
    /// The path, or `-` for standard input.
    pub stream: String,
    /// 1-based frame number; `None` for the stream header.
    pub frame: Option<u64>,
    /// Byte offset in the stream where the problem starts.
    pub offset: u64,
    pub kind: Y4mErrorKind,
}

fn frame_prefix(frame: Option<u64>) -> String {
    match frame {
        Some(n) => format!("frame {n}, "),
        None => "stream header, ".to_string(),
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Y4mErrorKind {
    #[error("not a YUV4MPEG2 stream (magic is {0:?})")]
    BadMagic(String),
    #[error("header has no {0} parameter")]
    MissingParam(char),
    #[error("bad {param} parameter {value:?}")]
    BadParam { param: char, value: String },
    #[error("unsupported colourspace {0:?} (vigil reads 8-bit 420, 422, 444 and mono)")]
    UnsupportedColourspace(String),
    #[error("header is not terminated within {MAX_HEADER} bytes")]
    HeaderTooLong,
    #[error("header is not ASCII text")]
    NotText,
    #[error("bad frame header {0:?} (expected FRAME)")]
    BadFrameHeader(String),
    #[error("truncated: frame needs {expected} bytes, stream ended after {got}")]
    Truncated { expected: usize, got: usize },
    #[error("stream ended inside a header")]
    UnexpectedEof,
    #[error("I/O error: {0}")]
    Io(#[from] io::Error),
}

/// The colourspaces vigil reads. Only the plane sizes matter: luma is read, chroma skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colourspace {
    C420jpeg,
    C420paldv,
    C420mpeg2,
    C420,
    C422,
    C444,
    Mono,
}

impl Colourspace {
    fn parse(tag: &str) -> Option<Self> {
        Some(match tag {
            "420jpeg" => Colourspace::C420jpeg,
            "420paldv" => Colourspace::C420paldv,
            "420mpeg2" => Colourspace::C420mpeg2,
            "420" => Colourspace::C420,
            "422" => Colourspace::C422,
            "444" => Colourspace::C444,
            "mono" => Colourspace::Mono,
            _ => return None,
        })
    }

    /// The tag as written after `C`.
    pub fn tag(self) -> &'static str {
        match self {
            Colourspace::C420jpeg => "420jpeg",
            Colourspace::C420paldv => "420paldv",
            Colourspace::C420mpeg2 => "420mpeg2",
            Colourspace::C420 => "420",
            Colourspace::C422 => "422",
            Colourspace::C444 => "444",
            Colourspace::Mono => "mono",
        }
    }

    /// Bytes of chroma after the `width * height` luma plane.
    pub fn chroma_len(self, width: usize, height: usize) -> usize {
        let half_w = width.div_ceil(2);
        let half_h = height.div_ceil(2);
        match self {
            Colourspace::C420jpeg
            | Colourspace::C420paldv
            | Colourspace::C420mpeg2
            | Colourspace::C420 => 2 * half_w * half_h,
            Colourspace::C422 => 2 * half_w * height,
            Colourspace::C444 => 2 * width * height,
            Colourspace::Mono => 0,
        }
    }
}

impl fmt::Display for Colourspace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "C{}", self.tag())
    }
}

/// The stream header's parameters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Y4mHeader {
    pub width: usize,
    pub height: usize,
    pub fps: Rational,
    pub colourspace: Colourspace,
    /// Header length in bytes, newline included: where the first frame starts.
    pub len: usize,
}

/// Reads frames (their luma planes) from a Y4M stream.
pub struct Y4mReader<R> {
    input: R,
    stream: String,
    header: Y4mHeader,
    /// Byte offset of the next unread byte.
    offset: u64,
    /// Frames read so far.
    frames: u64,
    pool: FramePool,
    line: Vec<u8>,
}

impl<R: BufRead> Y4mReader<R> {
    /// Reads the stream header. `stream` names the input in errors (a path, or `-`).
    pub fn new(mut input: R, stream: impl Into<String>) -> Result<Self, Y4mError> {
        let stream = stream.into();
        let mut line = Vec::with_capacity(128);
        let err = |offset: u64, kind| Y4mError {
            stream: stream.clone(),
            frame: None,
            offset,
            kind,
        };
        let n = read_header_line(&mut input, &mut line).map_err(|k| err(0, k))?;
        let header = parse_stream_header(&line, n).map_err(|(off, k)| err(off, k))?;
        Ok(Y4mReader {
            input,
            stream,
            offset: header.len as u64,
            header,
            frames: 0,
            pool: FramePool::default(),
            line,
        })
    }

    pub fn header(&self) -> &Y4mHeader {
        &self.header
    }

    /// Frames read so far.
    pub fn frames_read(&self) -> u64 {
        self.frames
    }

    /// Byte offset of the next unread byte.
    pub fn offset(&self) -> u64 {
        self.offset
    }

    fn error(&self, offset: u64, kind: Y4mErrorKind) -> Y4mError {
        Y4mError {
            stream: self.stream.clone(),
            frame: Some(self.frames + 1),
            offset,
            kind,
        }
    }

    /// The next frame's luma, stamped with its position in the stream (`seq / fps`);
    /// `Ok(None)` at a clean end of stream.
    pub fn read_frame(&mut self) -> Result<Option<Frame>, Y4mError> {
        let frame_start = self.offset;
        // A clean end of stream is an end exactly where a frame header would start.
        match self.input.fill_buf() {
            Ok([]) => return Ok(None),
            Ok(_) => {}
            Err(e) => return Err(self.error(frame_start, Y4mErrorKind::Io(e))),
        }
        let n = match read_header_line(&mut self.input, &mut self.line) {
            Ok(n) => n,
            Err(kind) => return Err(self.error(frame_start, kind)),
        };
        if let Err(kind) = check_frame_header(&self.line) {
            return Err(self.error(frame_start, kind));
        }
        self.offset += n as u64;

        let (w, h) = (self.header.width, self.header.height);
        let luma_len = w * h;
        let mut buf = self.pool.take(luma_len);
        let got = read_full(&mut self.input, buf.as_mut_slice())
            .map_err(|e| self.error(self.offset, e.into()))?;
        let chroma_len = self.header.colourspace.chroma_len(w, h);
        let expected = luma_len + chroma_len;
        if got < luma_len {
            return Err(self.error(self.offset, Y4mErrorKind::Truncated { expected, got }));
        }
        let skipped = io::copy(
            &mut (&mut self.input).take(chroma_len as u64),
            &mut io::sink(),
        )
        .map_err(|e| self.error(self.offset + luma_len as u64, e.into()))?
            as usize;
        if skipped < chroma_len {
            return Err(self.error(
                self.offset,
                Y4mErrorKind::Truncated {
                    expected,
                    got: luma_len + skipped,
                },
            ));
        }
        self.offset += expected as u64;
        let seq = self.frames;
        self.frames += 1;
        let ts = Timestamp::from_stream_offset(frame_offset(seq, self.header.fps));
        Frame::new(buf, w, h, w, seq, ts).map(Some).map_err(|e| {
            self.error(
                frame_start,
                Y4mErrorKind::BadParam {
                    param: 'W',
                    value: e.to_string(),
                },
            )
        })
    }
}

impl<R: BufRead + Seek> Y4mReader<R> {
    /// Goes back to the first frame (for looping a file). Frame numbers go on counting so
    /// that sequence numbers keep increasing.
    pub fn rewind(&mut self) -> Result<(), Y4mError> {
        let start = self.header.len as u64;
        self.input
            .seek(SeekFrom::Start(start))
            .map_err(|e| self.error(start, e.into()))?;
        self.offset = start;
        Ok(())
    }
}

/// Position of frame `seq` in a stream at `fps`.
fn frame_offset(seq: u64, fps: Rational) -> Duration {
    if fps.num == 0 {
        return Duration::ZERO;
    }
    Duration::from_nanos(
        (seq as u128 * 1_000_000_000u128 * fps.den as u128 / fps.num as u128) as u64,
    )
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_full(input: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match input.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

/// Reads one header line into `line` (newline excluded), at most [`MAX_HEADER`] bytes.
/// Returns the bytes consumed, newline included.
fn read_header_line(input: &mut impl BufRead, line: &mut Vec<u8>) -> Result<usize, Y4mErrorKind> {
    line.clear();
    let n = input
        .by_ref()
        .take(MAX_HEADER as u64 + 1)
        .read_until(b'\n', line)?;
    if line.last() == Some(&b'\n') {
        line.pop();
        return Ok(n);
    }
    if n > MAX_HEADER {
        Err(Y4mErrorKind::HeaderTooLong)
    } else {
        Err(Y4mErrorKind::UnexpectedEof)
    }
}

fn parse_stream_header(line: &[u8], len: usize) -> Result<Y4mHeader, (u64, Y4mErrorKind)> {
    if !line.starts_with(MAGIC) || !(line.len() == MAGIC.len() || line[MAGIC.len()] == b' ') {
        let shown = String::from_utf8_lossy(&line[..line.len().min(MAGIC.len())]).into_owned();
        return Err((0, Y4mErrorKind::BadMagic(shown)));
    }
    let text = std::str::from_utf8(line).map_err(|_| (0, Y4mErrorKind::NotText))?;
    let (mut width, mut height, mut fps) = (None, None, None);
    let mut colourspace = Colourspace::C420jpeg;
    let mut pos = MAGIC.len();
    for token in text[MAGIC.len()..].split(' ') {
        let at = pos as u64;
        pos += token.len() + 1;
        let Some(param) = token.chars().next() else {
            continue;
        };
        let value = &token[1..];
        let bad = || {
            (
                at,
                Y4mErrorKind::BadParam {
                    param,
                    value: value.to_string(),
                },
            )
        };
        match param {
            'W' => width = Some(parse_side(value).ok_or_else(bad)?),
            'H' => height = Some(parse_side(value).ok_or_else(bad)?),
            'F' => {
                fps = Some(
                    parse_ratio(value)
                        .filter(|r| r.num > 0 && r.den > 0)
                        .ok_or_else(bad)?,
                )
            }
            'C' => {
                colourspace = Colourspace::parse(value)
                    .ok_or_else(|| (at, Y4mErrorKind::UnsupportedColourspace(value.to_string())))?
            }
            // Interlacing, aspect ratio and extensions (XCOLORRANGE=FULL, XYSCSS=...) do not
            // change the luma plane.
            'I' | 'A' | 'X' => {}
            _ => return Err(bad()),
        }
    }
    Ok(Y4mHeader {
        width: width.ok_or((0, Y4mErrorKind::MissingParam('W')))?,
        height: height.ok_or((0, Y4mErrorKind::MissingParam('H')))?,
        fps: fps.ok_or((0, Y4mErrorKind::MissingParam('F')))?,
        colourspace,
        len,
    })
}

fn parse_side(value: &str) -> Option<usize> {
    value
        .parse::<usize>()
        .ok()
        .filter(|&v| v > 0 && v <= MAX_SIDE)
}

fn parse_ratio(value: &str) -> Option<Rational> {
    let (num, den) = value.split_once(':')?;
    Some(Rational::new(num.parse().ok()?, den.parse().ok()?))
}

/// A frame header is `FRAME`, optionally followed by space-separated parameters (which
/// vigil ignores: per-frame interlacing and extensions do not change the planes).
fn check_frame_header(line: &[u8]) -> Result<(), Y4mErrorKind> {
    if line.starts_with(b"FRAME") && (line.len() == 5 || line[5] == b' ') {
        Ok(())
    } else {
        let shown = String::from_utf8_lossy(&line[..line.len().min(32)]).into_owned();
        Err(Y4mErrorKind::BadFrameHeader(shown))
    }
}

/// Writes grey frames as Y4M.
pub struct Y4mWriter<W: Write> {
    out: W,
    width: usize,
    height: usize,
    /// Neutral chroma written after each luma plane (empty for mono).
    chroma: Vec<u8>,
}

impl<W: Write> Y4mWriter<W> {
    /// Writes the stream header. `Colourspace::Mono` writes `Cmono XCOLORRANGE=FULL` (what
    /// ffmpeg's `-pix_fmt gray` reads back unchanged); other colourspaces get neutral chroma.
    pub fn new(
        mut out: W,
        width: usize,
        height: usize,
        fps: Rational,
        colourspace: Colourspace,
    ) -> io::Result<Self> {
        let range = if colourspace == Colourspace::Mono {
            " XCOLORRANGE=FULL"
        } else {
            ""
        };
        writeln!(
            out,
            "YUV4MPEG2 W{width} H{height} F{}:{} Ip A1:1 {colourspace}{range}",
            fps.num, fps.den
        )?;
        Ok(Y4mWriter {
            out,
            width,
            height,
            chroma: vec![128; colourspace.chroma_len(width, height)],
        })
    }

    /// Writes one frame; its size must be the stream's.
    pub fn write_frame(&mut self, frame: &Frame) -> io::Result<()> {
        if frame.width() != self.width || frame.height() != self.height {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "frame is {}x{}, stream is {}x{}",
                    frame.width(),
                    frame.height(),
                    self.width,
                    self.height
                ),
            ));
        }
        self.out.write_all(b"FRAME\n")?;
        for y in 0..frame.height() {
            self.out.write_all(frame.row(y))?;
        }
        self.out.write_all(&self.chroma)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Options for a Y4M file as a live source.
#[derive(Debug, Clone, Copy, Default)]
pub struct Y4mOptions {
    /// Sleep so frames come at the stream's frame rate, stamped with the real clock.
    pub realtime: bool,
    /// Start again at the first frame after the last (files only, not stdin).
    pub looping: bool,
}

enum Input {
    File(BufReader<File>),
    Stdin(BufReader<io::Stdin>),
}

impl Read for Input {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Input::File(r) => r.read(buf),
            Input::Stdin(r) => r.read(buf),
        }
    }
}

impl BufRead for Input {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        match self {
            Input::File(r) => r.fill_buf(),
            Input::Stdin(r) => r.fill_buf(),
        }
    }

    fn consume(&mut self, amt: usize) {
        match self {
            Input::File(r) => r.consume(amt),
            Input::Stdin(r) => r.consume(amt),
        }
    }
}

impl Seek for Input {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match self {
            Input::File(r) => r.seek(pos),
            Input::Stdin(_) => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                "standard input cannot be rewound",
            )),
        }
    }
}

/// A Y4M file (or `-` for standard input) as a [`FrameSource`].
pub struct Y4mSource {
    reader: Y4mReader<Input>,
    info: SourceInfo,
    options: Y4mOptions,
    /// Frames delivered, across loops: the sequence number of the next frame.
    seq: u64,
    /// Real-time pacing: when frame 0 was due, and the frame period.
    started: Option<Instant>,
    period: Duration,
}

impl Y4mSource {
    /// Opens `path` (`-` reads standard input).
    pub fn open(path: &Path, options: Y4mOptions) -> Result<Self, SourceError> {
        let name = path.display().to_string();
        let input = if name == "-" {
            Input::Stdin(BufReader::with_capacity(1 << 16, io::stdin()))
        } else {
            let file = File::open(path).map_err(|source| SourceError::Io {
                what: format!("cannot open {name}"),
                source,
            })?;
            Input::File(BufReader::with_capacity(1 << 16, file))
        };
        if options.looping && name == "-" {
            return Err(SourceError::Config("standard input cannot loop".into()));
        }
        let reader = Y4mReader::new(input, name.clone())?;
        let h = reader.header().clone();
        let period = Duration::from_secs_f64(1.0 / h.fps.as_f64());
        Ok(Y4mSource {
            info: SourceInfo {
                kind: SourceKind::Y4m,
                name,
                detail: format!("YUV4MPEG2 {}", h.colourspace),
                format: h.colourspace.to_string(),
                width: h.width,
                height: h.height,
                fps: Some(h.fps),
            },
            reader,
            options,
            seq: 0,
            started: None,
            period,
        })
    }

    fn restamp(&self, frame: Frame) -> Result<Frame, SourceError> {
        let ts = if self.options.realtime {
            Timestamp::now()
        } else {
            Timestamp::from_stream_offset(frame_offset(
                self.seq,
                self.info.fps.unwrap_or(Rational::new(15, 1)),
            ))
        };
        let (w, h, s) = (frame.width(), frame.height(), frame.stride());
        Ok(Frame::new(frame.into_buf(), w, h, s, self.seq, ts)?)
    }
}

impl FrameSource for Y4mSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        let mut frame = self.reader.read_frame()?;
        if frame.is_none() && self.options.looping && self.seq > 0 {
            self.reader.rewind()?;
            frame = self.reader.read_frame()?;
        }
        let Some(frame) = frame else { return Ok(None) };
        if self.options.realtime {
            let started = *self.started.get_or_insert_with(Instant::now);
            let due = started + self.period * (self.seq as u32);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            } else if now - due > self.period * 4 {
                // Far behind (the process was stopped, or the reader is slow): start the
                // schedule afresh rather than burst to catch up.
                self.started = Some(now - self.period * (self.seq as u32));
            }
        }
        let frame = self.restamp(frame)?;
        self.seq += 1;
        Ok(Some(frame))
    }
}
