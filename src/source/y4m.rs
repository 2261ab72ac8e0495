//! YUV4MPEG2 (Y4M): the uncompressed stream format ffmpeg, x264 and most tools speak.
//!
//! vigil reads only the luma plane and skips chroma, so every 8-bit colourspace works:
//! `C420`, `C420jpeg`, `C420paldv`, `C420mpeg2`, `C422`, `C444`, `Cmono` (ffmpeg writes
//! `-pix_fmt gray` as `Cmono` with `XCOLORRANGE=FULL`). Unknown `X` tags are ignored, as the
//! format asks; so are other parameters vigil has no use for (interlacing, aspect ratio).
//! `C444alpha` is read too (its alpha plane is skipped like chroma); deeper colourspaces
//! (`C420p10`, `Cmono16`, ...) are an error.
//!
//! The luma plane is taken as stored, without range conversion: ffmpeg's own
//! `-pix_fmt gray` conversion of a limited-range (`yuv420p`) clip stretches 16-235 to 0-255,
//! vigil does not (the V4L2 path takes the Y of YUYV the same way).
//!
//! Every error names the stream, the frame (1-based, counted from the start of the file) and
//! the byte offset where the broken element starts: the stream header (0), the offending
//! header parameter, the `FRAME` line, or, for a truncated frame, the frame's first data byte
//! (the message says how many of its bytes were there).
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
    #[error(
        "unsupported colourspace {0:?} (vigil reads 8-bit 420jpeg, 420paldv, 420mpeg2, 420, 422, \
         444, 444alpha and mono)"
    )]
    UnsupportedColourspace(String),
    #[error("header is not terminated within {MAX_HEADER} bytes")]
    HeaderTooLong,
    #[error("header is not ASCII text")]
    NotText,
    #[error("the stream is empty")]
    Empty,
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
    /// 4:4:4 with an alpha plane after the chroma (ffmpeg's `yuva444p`).
    C444alpha,
    Mono,
}

impl Colourspace {
    /// Every colourspace vigil reads.
    pub const ALL: [Colourspace; 8] = [
        Colourspace::C420jpeg,
        Colourspace::C420paldv,
        Colourspace::C420mpeg2,
        Colourspace::C420,
        Colourspace::C422,
        Colourspace::C444,
        Colourspace::C444alpha,
        Colourspace::Mono,
    ];

    fn parse(tag: &str) -> Option<Self> {
        Some(match tag {
            "420jpeg" => Colourspace::C420jpeg,
            "420paldv" => Colourspace::C420paldv,
            "420mpeg2" => Colourspace::C420mpeg2,
            "420" => Colourspace::C420,
            "422" => Colourspace::C422,
            "444" => Colourspace::C444,
            "444alpha" => Colourspace::C444alpha,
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
            Colourspace::C444alpha => "444alpha",
            Colourspace::Mono => "mono",
        }
    }

    /// Bytes after the `width * height` luma plane: chroma, and alpha for `C444alpha`.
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
            Colourspace::C444alpha => 3 * width * height,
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
        let read = read_header_line(&mut input, &mut line).map_err(|e| err(0, e.into()))?;
        let header = parse_stream_header(&line, read).map_err(|(off, k)| err(off, k))?;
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

    /// Frames read so far (since the start, or since the last rewind).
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
            Err(e) => return Err(self.error(frame_start, e.into())),
        }
        let read = read_header_line(&mut self.input, &mut self.line)
            .map_err(|e| self.error(frame_start, e.into()))?;
        check_frame_header(&self.line, read).map_err(|kind| self.error(frame_start, kind))?;
        self.offset += read.consumed as u64;

        let data_start = self.offset;
        let (w, h) = (self.header.width, self.header.height);
        let luma_len = w * h;
        let chroma_len = self.header.colourspace.chroma_len(w, h);
        let expected = luma_len + chroma_len;
        let mut buf = self.pool.take(luma_len);
        let got = read_full(&mut self.input, buf.as_mut_slice())
            .map_err(|e| self.error(data_start, e.into()))?;
        let skipped = if got == luma_len {
            io::copy(
                &mut (&mut self.input).take(chroma_len as u64),
                &mut io::sink(),
            )
            .map_err(|e| self.error(data_start, e.into()))? as usize
        } else {
            0
        };
        if got + skipped < expected {
            let got = got + skipped;
            return Err(self.error(data_start, Y4mErrorKind::Truncated { expected, got }));
        }
        self.offset += expected as u64;
        let seq = self.frames;
        self.frames += 1;
        let ts = Timestamp::from_stream_offset(frame_offset(seq, self.header.fps));
        // The header check (W, H > 0) and the buffer length make this infallible.
        let frame = Frame::new(buf, w, h, w, seq, ts).map_err(|e| {
            self.error(
                frame_start,
                Y4mErrorKind::Io(io::Error::new(io::ErrorKind::InvalidData, e)),
            )
        })?;
        Ok(Some(frame))
    }
}

impl<R: BufRead + Seek> Y4mReader<R> {
    /// Goes back to the first frame (for looping a file). Frame numbers in errors start
    /// again from 1, so they keep naming frames of the file; [`Y4mSource`] keeps its own
    /// increasing sequence numbers.
    pub fn rewind(&mut self) -> Result<(), Y4mError> {
        let start = self.header.len as u64;
        self.input
            .seek(SeekFrom::Start(start))
            .map_err(|e| self.error(start, e.into()))?;
        self.offset = start;
        self.frames = 0;
        Ok(())
    }
}

/// Position of frame `seq` in a stream at `fps`.
fn frame_offset(seq: u64, fps: Rational) -> Duration {
    if fps.num == 0 {
        return Duration::ZERO;
    }
    let nanos = u128::from(seq) * 1_000_000_000 * u128::from(fps.den) / u128::from(fps.num);
    Duration::from_nanos(u64::try_from(nanos).unwrap_or(u64::MAX))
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

/// What [`read_header_line`] found.
#[derive(Debug, Clone, Copy)]
struct HeaderLine {
    /// Bytes consumed, newline included.
    consumed: usize,
    /// Whether a newline ended the line (else the stream or the length limit did).
    terminated: bool,
}

impl HeaderLine {
    /// Why an unterminated line ended.
    fn unterminated(self) -> Y4mErrorKind {
        if self.consumed > MAX_HEADER {
            Y4mErrorKind::HeaderTooLong
        } else {
            Y4mErrorKind::UnexpectedEof
        }
    }
}

/// Reads one header line into `line` (newline excluded), at most [`MAX_HEADER`] bytes.
fn read_header_line(input: &mut impl BufRead, line: &mut Vec<u8>) -> io::Result<HeaderLine> {
    line.clear();
    let consumed = input
        .by_ref()
        .take(MAX_HEADER as u64 + 1)
        .read_until(b'\n', line)?;
    let terminated = line.last() == Some(&b'\n');
    if terminated {
        line.pop();
    }
    Ok(HeaderLine {
        consumed,
        terminated,
    })
}

/// Whether `line` starts with `word` as a whole token (or is a cut-off prefix of it, when
/// `partial`).
fn starts_with_word(line: &[u8], word: &[u8], partial: bool) -> bool {
    if line.len() < word.len() {
        return partial && word.starts_with(line);
    }
    line.starts_with(word) && (line.len() == word.len() || line[word.len()] == b' ')
}

fn parse_stream_header(line: &[u8], read: HeaderLine) -> Result<Y4mHeader, (u64, Y4mErrorKind)> {
    if read.consumed == 0 {
        return Err((0, Y4mErrorKind::Empty));
    }
    // A stream cut short inside the magic is truncated; anything else is not Y4M at all.
    if !starts_with_word(line, MAGIC, !read.terminated) {
        let shown = String::from_utf8_lossy(&line[..line.len().min(MAGIC.len())]).into_owned();
        return Err((0, Y4mErrorKind::BadMagic(shown)));
    }
    if !read.terminated {
        return Err((0, read.unterminated()));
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
        let value = &token[param.len_utf8()..];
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
            // Interlacing (I), aspect ratio (A), extensions (X: XCOLORRANGE=FULL, XYSCSS=...)
            // and anything newer do not change the luma plane.
            _ => {}
        }
    }
    Ok(Y4mHeader {
        width: width.ok_or((0, Y4mErrorKind::MissingParam('W')))?,
        height: height.ok_or((0, Y4mErrorKind::MissingParam('H')))?,
        fps: fps.ok_or((0, Y4mErrorKind::MissingParam('F')))?,
        colourspace,
        len: read.consumed,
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
/// vigil ignores: per-frame interlacing and extensions do not change the planes). Bytes that
/// cannot begin a frame header are a bad header even when the stream ends inside them
/// (garbage after the last frame); a cut-off `FRAME` line is a truncated one.
fn check_frame_header(line: &[u8], read: HeaderLine) -> Result<(), Y4mErrorKind> {
    if !starts_with_word(line, b"FRAME", !read.terminated) {
        let shown = String::from_utf8_lossy(&line[..line.len().min(32)]).into_owned();
        return Err(Y4mErrorKind::BadFrameHeader(shown));
    }
    if !read.terminated {
        return Err(read.unterminated());
    }
    Ok(())
}

/// Writes grey frames as Y4M.
pub struct Y4mWriter<W: Write> {
    out: W,
    width: usize,
    height: usize,
    /// Written after each luma plane: neutral chroma (empty for mono), opaque alpha.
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
        // Neutral chroma; an alpha plane (C444alpha) is opaque.
        let mut chroma = vec![128; colourspace.chroma_len(width, height)];
        if colourspace == Colourspace::C444alpha {
            chroma[2 * width * height..].fill(255);
        }
        Ok(Y4mWriter {
            out,
            width,
            height,
            chroma,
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
    /// Real-time pacing: when the next frame is due, and the frame period.
    next_due: Option<Instant>,
    period: Duration,
}

impl Y4mSource {
    /// Opens `path` (`-` reads standard input).
    pub fn open(path: &Path, options: Y4mOptions) -> Result<Self, SourceError> {
        let name = path.display().to_string();
        if options.looping && name == "-" {
            return Err(SourceError::Config("standard input cannot loop".into()));
        }
        let input = if name == "-" {
            Input::Stdin(BufReader::with_capacity(1 << 16, io::stdin()))
        } else {
            let file = File::open(path).map_err(|source| SourceError::Io {
                what: format!("cannot open {name}"),
                source,
            })?;
            Input::File(BufReader::with_capacity(1 << 16, file))
        };
        let reader = Y4mReader::new(input, name.clone())?;
        let h = reader.header().clone();
        let period = frame_offset(1, h.fps);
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
            next_due: None,
            period,
        })
    }

    /// Sleeps until the current frame is due. The schedule advances by one period per frame
    /// (no drift); when far behind (the process was stopped, or the consumer is slow) it
    /// starts afresh rather than burst frames to catch up.
    fn pace(&mut self) {
        let now = Instant::now();
        let due = *self.next_due.get_or_insert(now);
        let due = if due > now {
            std::thread::sleep(due - now);
            due
        } else if now - due > self.period * 4 {
            now
        } else {
            due
        };
        self.next_due = Some(due + self.period);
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
            self.pace();
        }
        let frame = self.restamp(frame)?;
        self.seq += 1;
        Ok(Some(frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::io::Cursor;

    const HEADER: &[u8] = b"YUV4MPEG2 W4 H2 F15:1 Cmono\n";

    /// A 4x2 mono stream of `frames` frames whose pixels are `frame * 10 + index`.
    fn mono_stream(frames: u8) -> Vec<u8> {
        let mut s = HEADER.to_vec();
        for f in 0..frames {
            s.extend_from_slice(b"FRAME\n");
            s.extend((0..8).map(|i| f * 10 + i));
        }
        s
    }

    fn open(bytes: &[u8]) -> Result<Y4mReader<Cursor<&[u8]>>, Y4mError> {
        Y4mReader::new(Cursor::new(bytes), "clip.y4m")
    }

    fn read_all(bytes: &[u8]) -> Result<Vec<Vec<u8>>, Y4mError> {
        let mut r = open(bytes)?;
        let mut frames = Vec::new();
        while let Some(f) = r.read_frame()? {
            frames.push(f.to_packed());
        }
        Ok(frames)
    }

    /// The error reading `bytes` gives, as (frame, offset, kind).
    fn error_of(bytes: &[u8]) -> (Option<u64>, u64, Y4mErrorKind) {
        let e = read_all(bytes).expect_err("the stream is malformed");
        assert_eq!(e.stream, "clip.y4m");
        (e.frame, e.offset, e.kind)
    }

    #[test]
    fn reads_frames_and_positions() {
        let s = mono_stream(3);
        let mut r = open(&s).unwrap();
        let h = r.header().clone();
        assert_eq!(
            (h.width, h.height, h.fps, h.colourspace),
            (4, 2, Rational::new(15, 1), Colourspace::Mono)
        );
        assert_eq!(h.len, HEADER.len());
        let f = r.read_frame().unwrap().unwrap();
        assert_eq!(f.to_packed(), (0..8).collect::<Vec<u8>>());
        assert_eq!(f.seq(), 0);
        let f = r.read_frame().unwrap().unwrap();
        assert_eq!((f.seq(), f.pixel(3, 1)), (1, 17));
        assert_eq!(f.timestamp().mono, Duration::from_nanos(66_666_666));
        assert_eq!(r.offset(), (HEADER.len() + 2 * 14) as u64);
        assert!(r.read_frame().unwrap().is_some());
        assert!(r.read_frame().unwrap().is_none());
        assert_eq!(r.frames_read(), 3);
    }

    #[test]
    fn bad_magic() {
        let (frame, offset, kind) = error_of(b"YUV4MPEG W4 H2 F15:1\n");
        assert_eq!((frame, offset), (None, 0));
        assert!(matches!(kind, Y4mErrorKind::BadMagic(m) if m == "YUV4MPEG "));
        // A PNG is not a truncated Y4M, however short.
        assert!(matches!(error_of(b"\x89PNG").2, Y4mErrorKind::BadMagic(_)));
        assert!(matches!(
            error_of(b"YUV4MPEG2X W4\n").2,
            Y4mErrorKind::BadMagic(_)
        ));
    }

    #[test]
    fn missing_parameters() {
        for (header, param) in [
            (&b"YUV4MPEG2 H2 F15:1\n"[..], 'W'),
            (b"YUV4MPEG2 W4 F15:1\n", 'H'),
            (b"YUV4MPEG2 W4 H2 Cmono\n", 'F'),
        ] {
            let (frame, offset, kind) = error_of(header);
            assert_eq!((frame, offset), (None, 0));
            assert!(
                matches!(kind, Y4mErrorKind::MissingParam(p) if p == param),
                "{kind}"
            );
        }
    }

    #[test]
    fn bad_parameters_point_at_the_parameter() {
        // "YUV4MPEG2 W4 H2 " is 16 bytes: F starts there.
        let (_, offset, kind) = error_of(b"YUV4MPEG2 W4 H2 F15:0\n");
        assert_eq!(offset, 16);
        assert!(matches!(kind, Y4mErrorKind::BadParam { param: 'F', .. }));
        let (_, offset, kind) = error_of(b"YUV4MPEG2 W0 H2 F15:1\n");
        assert_eq!(offset, 10);
        assert!(matches!(kind, Y4mErrorKind::BadParam { param: 'W', value } if value == "0"));
        let (_, offset, _) = error_of(b"YUV4MPEG2  W4 Hx F15:1\n");
        assert_eq!(offset, 14, "a doubled space still counts");
    }

    #[test]
    fn unsupported_colourspaces() {
        for cs in ["420p10", "mono16", "444p12", "411", "é"] {
            let header = format!("YUV4MPEG2 W4 H2 F15:1 C{cs}\n");
            let (frame, offset, kind) = error_of(header.as_bytes());
            assert_eq!((frame, offset), (None, 22));
            assert!(
                matches!(&kind, Y4mErrorKind::UnsupportedColourspace(c) if c == cs),
                "{kind}"
            );
        }
    }

    #[test]
    fn bad_frame_header_names_frame_and_offset() {
        let mut s = mono_stream(2);
        let second = HEADER.len() + 14;
        s[second..second + 5].copy_from_slice(b"FRAMX");
        let (frame, offset, kind) = error_of(&s);
        assert_eq!((frame, offset), (Some(2), second as u64));
        assert!(matches!(kind, Y4mErrorKind::BadFrameHeader(h) if h == "FRAMX"));
        // FRAME must be a whole word.
        let mut s = mono_stream(1);
        s[HEADER.len() + 5] = b'S';
        assert!(matches!(error_of(&s).2, Y4mErrorKind::BadFrameHeader(_)));
    }

    #[test]
    fn truncated_frame_points_at_its_data() {
        let mut s = mono_stream(3);
        s.truncate(s.len() - 3);
        let (frame, offset, kind) = error_of(&s);
        assert_eq!(
            (frame, offset),
            (Some(3), (HEADER.len() + 2 * 14 + 6) as u64)
        );
        assert!(
            matches!(
                kind,
                Y4mErrorKind::Truncated {
                    expected: 8,
                    got: 5
                }
            ),
            "{kind}"
        );
    }

    #[test]
    fn truncated_chroma_counts_as_truncated() {
        let mut s = b"YUV4MPEG2 W2 H2 F15:1 C420\n".to_vec();
        s.extend_from_slice(b"FRAME\n");
        s.extend_from_slice(&[1, 2, 3, 4, 128]);
        let (frame, offset, kind) = error_of(&s);
        assert_eq!((frame, offset), (Some(1), 27 + 6));
        assert!(
            matches!(
                kind,
                Y4mErrorKind::Truncated {
                    expected: 6,
                    got: 5
                }
            ),
            "{kind}"
        );
    }

    #[test]
    fn truncated_headers() {
        let (frame, offset, kind) = error_of(b"YUV4MPEG2 W4 H2");
        assert_eq!((frame, offset), (None, 0));
        assert!(matches!(kind, Y4mErrorKind::UnexpectedEof));
        assert!(matches!(error_of(b"YUV4").2, Y4mErrorKind::UnexpectedEof));
        // The stream ends inside the third frame's header.
        let mut s = mono_stream(2);
        s.extend_from_slice(b"FRA");
        let (frame, offset, kind) = error_of(&s);
        assert_eq!((frame, offset), (Some(3), (HEADER.len() + 2 * 14) as u64));
        assert!(matches!(kind, Y4mErrorKind::UnexpectedEof));
        let mut s = mono_stream(1);
        s.extend_from_slice(b"FRAME Ip");
        assert!(matches!(error_of(&s).2, Y4mErrorKind::UnexpectedEof));
    }

    #[test]
    fn garbage_after_the_last_frame() {
        let mut s = mono_stream(2);
        let end = s.len() as u64;
        s.extend_from_slice(b"\0\0junk");
        let (frame, offset, kind) = error_of(&s);
        assert_eq!((frame, offset), (Some(3), end));
        assert!(matches!(kind, Y4mErrorKind::BadFrameHeader(_)), "{kind}");
        // The frames before it were delivered.
        let mut r = open(&s).unwrap();
        assert!(r.read_frame().unwrap().is_some());
        assert!(r.read_frame().unwrap().is_some());
        assert!(r.read_frame().is_err());
    }

    #[test]
    fn overlong_and_empty_headers() {
        let mut s = b"YUV4MPEG2 W4 H2 F15:1 X".to_vec();
        s.extend(std::iter::repeat_n(b'a', 2000));
        assert!(matches!(error_of(&s).2, Y4mErrorKind::HeaderTooLong));
        let mut s = mono_stream(1);
        s.extend_from_slice(b"FRAME ");
        s.extend(std::iter::repeat_n(b'x', 2000));
        let (frame, _, kind) = error_of(&s);
        assert_eq!(frame, Some(2));
        assert!(matches!(kind, Y4mErrorKind::HeaderTooLong));
        assert!(matches!(error_of(b"").2, Y4mErrorKind::Empty));
        assert!(matches!(
            error_of(b"YUV4MPEG2 W4 H2 F15:1 \xff\n").2,
            Y4mErrorKind::NotText
        ));
    }

    #[test]
    fn error_message_names_stream_frame_and_offset() {
        let mut s = mono_stream(1);
        s.truncate(s.len() - 1);
        let e = read_all(&s).unwrap_err();
        assert_eq!(
            e.to_string(),
            "clip.y4m: frame 1, byte offset 34: truncated: frame needs 8 bytes, stream ended after 7"
        );
        let e = read_all(b"YUV4MPEG2 W4 H2\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "clip.y4m: stream header, byte offset 0: header has no F parameter"
        );
    }

    #[test]
    fn extensions_and_frame_parameters_are_ignored() {
        let mut s =
            b"YUV4MPEG2 W4 H2 F30000:1001 It A10:11 Cmono XCOLORRANGE=FULL XVENDOR=x Zfuture\n"
                .to_vec();
        s.extend_from_slice(b"FRAME Ib XFOO=1\n");
        s.extend(0..8u8);
        s.extend_from_slice(b"FRAME\n");
        s.extend(10..18u8);
        let r = open(&s).unwrap();
        assert_eq!(r.header().fps, Rational::new(30000, 1001));
        let frames = read_all(&s).unwrap();
        assert_eq!(frames, [(0..8).collect::<Vec<u8>>(), (10..18).collect()]);
    }

    #[test]
    fn every_colourspace_reads_its_luma() {
        // 5x3: odd sizes round chroma up (ceil(5/2) x ceil(3/2) per 4:2:0 plane).
        let luma: Vec<u8> = (0..15).collect();
        let chroma_bytes = |cs: Colourspace| match cs {
            Colourspace::Mono => 0,
            Colourspace::C422 => 2 * 3 * 3,
            Colourspace::C444 => 2 * 15,
            Colourspace::C444alpha => 3 * 15,
            _ => 2 * 3 * 2,
        };
        for cs in Colourspace::ALL {
            assert_eq!(cs.chroma_len(5, 3), chroma_bytes(cs), "{cs}");
            let mut s = format!("YUV4MPEG2 W5 H3 F15:1 {cs}\n").into_bytes();
            for _ in 0..2 {
                s.extend_from_slice(b"FRAME\n");
                s.extend_from_slice(&luma);
                // Chroma that is not the luma, so a wrong plane size shows.
                s.extend(std::iter::repeat_n(200u8, chroma_bytes(cs)));
            }
            let r = open(&s).unwrap();
            assert_eq!(r.header().colourspace, cs);
            assert_eq!(read_all(&s).unwrap(), [luma.clone(), luma.clone()], "{cs}");
        }
        // No C parameter means 4:2:0 (jpeg siting).
        let r = open(b"YUV4MPEG2 W4 H2 F15:1\n").unwrap();
        assert_eq!(r.header().colourspace, Colourspace::C420jpeg);
    }

    #[test]
    fn rewind_restarts_frame_numbers() {
        let mut s = mono_stream(2);
        s.extend_from_slice(b"FRAME\n");
        let mut r = open(&s).unwrap();
        r.read_frame().unwrap();
        r.rewind().unwrap();
        assert_eq!(r.read_frame().unwrap().unwrap().pixel(0, 0), 0);
        r.read_frame().unwrap();
        let e = r.read_frame().unwrap_err();
        assert_eq!(e.frame, Some(3), "frames are numbered within the file");
    }

    #[test]
    fn writer_refuses_a_frame_of_another_size() {
        let mut w =
            Y4mWriter::new(Vec::new(), 4, 2, Rational::new(15, 1), Colourspace::Mono).unwrap();
        let f = Frame::from_vec(2, 2, vec![0; 4], 0).unwrap();
        assert_eq!(
            w.write_frame(&f).unwrap_err().kind(),
            io::ErrorKind::InvalidInput
        );
    }

    #[test]
    fn writer_header_and_neutral_planes() {
        let mut w = Y4mWriter::new(
            Vec::new(),
            2,
            2,
            Rational::new(15, 1),
            Colourspace::C444alpha,
        )
        .unwrap();
        w.write_frame(&Frame::from_vec(2, 2, vec![1, 2, 3, 4], 0).unwrap())
            .unwrap();
        let out = w.into_inner();
        let header = b"YUV4MPEG2 W2 H2 F15:1 Ip A1:1 C444alpha\nFRAME\n";
        assert_eq!(&out[..header.len()], header);
        let planes = &out[header.len()..];
        assert_eq!(planes, [&[1, 2, 3, 4][..], &[128; 8], &[255; 4]].concat());
        let w = Y4mWriter::new(Vec::new(), 2, 2, Rational::new(15, 1), Colourspace::Mono).unwrap();
        assert_eq!(
            w.into_inner(),
            b"YUV4MPEG2 W2 H2 F15:1 Ip A1:1 Cmono XCOLORRANGE=FULL\n"
        );
    }

    proptest! {
        #[test]
        fn round_trip(
            w in 1usize..24,
            h in 1usize..24,
            cs in prop::sample::select(Colourspace::ALL.to_vec()),
            fps in 1u32..120,
            seeds in prop::collection::vec(any::<u64>(), 1..5),
        ) {
            let frames: Vec<Vec<u8>> = seeds
                .iter()
                .map(|s| (0..w * h).map(|i| (s.wrapping_mul(i as u64 + 1) >> 24) as u8).collect())
                .collect();
            let mut writer = Y4mWriter::new(Vec::new(), w, h, Rational::new(fps, 1), cs).unwrap();
            for (i, f) in frames.iter().enumerate() {
                writer.write_frame(&Frame::from_vec(w, h, f.clone(), i as u64).unwrap()).unwrap();
            }
            let bytes = writer.into_inner();
            let mut r = open(&bytes).unwrap();
            prop_assert_eq!((r.header().width, r.header().height), (w, h));
            prop_assert_eq!(r.header().colourspace, cs);
            prop_assert_eq!(r.header().fps, Rational::new(fps, 1));
            for (i, f) in frames.iter().enumerate() {
                let got = r.read_frame().unwrap().unwrap();
                prop_assert_eq!(got.seq(), i as u64);
                prop_assert_eq!(&got.to_packed(), f);
            }
            prop_assert!(r.read_frame().unwrap().is_none());
            prop_assert_eq!(r.offset(), bytes.len() as u64);
        }

        /// Whatever the bytes, reading gives frames or an error, never a panic.
        #[test]
        fn arbitrary_bytes_never_panic(tail in prop::collection::vec(any::<u8>(), 0..200)) {
            let mut s = b"YUV4MPEG2 W3 H2 F15:1 C420 ".to_vec();
            s.extend_from_slice(&tail);
            let _ = read_all(&s);
            let mut s = mono_stream(1);
            s.extend_from_slice(&tail);
            let _ = read_all(&s);
        }
    }
}
