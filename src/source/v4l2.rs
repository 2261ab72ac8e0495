//! V4L2 capture (crate `v4l`): format negotiation, mmap streaming with a poll timeout, and
//! conversion of each buffer to the grey frame.
//!
//! The source opens the device once; when it fails (unplugged, EIO, a fatal streaming
//! error) `next_frame` returns [`SourceError::Device`] and the caller drops the source and
//! opens a new one. A buffer that cannot be converted (flagged by the driver, a corrupt
//! JPEG, too short) is [`SourceError::CorruptFrame`]: the caller counts it and goes on.

use std::io;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use v4l::buffer::{Flags as BufFlags, Metadata, Type as BufType};
use v4l::capability::Flags as CapFlags;
use v4l::device::Device;
use v4l::format::{Format, FourCC};
use v4l::fraction::Fraction;
use v4l::io::mmap::Stream as MmapStream;
use v4l::io::traits::{CaptureStream, Stream as _};
use v4l::video::Capture;
use v4l::video::capture::Parameters;

use super::convert::{self, Layout, PixelFormat};
use super::{FrameSource, Rational, SourceError, SourceInfo, SourceKind};
use crate::frame::{Frame, FramePool, Timestamp};

/// Which pixel format to ask the driver for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum FormatRequest {
    /// GREY, then YUYV, then NV12/YU12, then MJPG: whichever the device offers first.
    #[default]
    #[serde(rename = "auto")]
    Auto,
    Grey,
    Yuyv,
    Nv12,
    Yu12,
    Mjpg,
}

impl FormatRequest {
    /// The one format asked for, `None` for `auto`.
    pub fn pixel_format(self) -> Option<PixelFormat> {
        match self {
            FormatRequest::Auto => None,
            FormatRequest::Grey => Some(PixelFormat::Grey),
            FormatRequest::Yuyv => Some(PixelFormat::Yuyv),
            FormatRequest::Nv12 => Some(PixelFormat::Nv12),
            FormatRequest::Yu12 => Some(PixelFormat::Yu12),
            FormatRequest::Mjpg => Some(PixelFormat::Mjpg),
        }
    }
}

impl std::str::FromStr for FormatRequest {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_uppercase().as_str() {
            "AUTO" => Ok(FormatRequest::Auto),
            "GREY" | "GRAY" => Ok(FormatRequest::Grey),
            "YUYV" => Ok(FormatRequest::Yuyv),
            "NV12" => Ok(FormatRequest::Nv12),
            "YU12" | "I420" => Ok(FormatRequest::Yu12),
            "MJPG" | "MJPEG" => Ok(FormatRequest::Mjpg),
            _ => Err(format!(
                "unknown pixel format {s:?} (expected auto, GREY, YUYV, NV12, YU12 or MJPG)"
            )),
        }
    }
}

/// How to open a V4L2 capture device.
#[derive(Debug, Clone, PartialEq)]
pub struct V4l2Options {
    /// `/dev/videoN` or a `/dev/v4l/by-id/...` link.
    pub device: PathBuf,
    pub format: FormatRequest,
    /// Requested capture size (the driver may grant another).
    pub width: u32,
    pub height: u32,
    /// Requested frame rate (the driver may grant another); `None` keeps the driver's.
    pub fps: Option<Rational>,
    /// Optional processing size: frames are scaled down to it after capture.
    pub process_size: Option<(usize, usize)>,
    /// How long to wait for a frame before reporting a stalled camera.
    pub timeout: Duration,
    /// mmap buffers to queue with the driver.
    pub buffers: u32,
}

impl V4l2Options {
    /// 640x480 in the preferred format at the driver's rate, 2 s timeout, 4 buffers.
    pub fn new(device: impl Into<PathBuf>) -> Self {
        V4l2Options {
            device: device.into(),
            format: FormatRequest::Auto,
            width: 640,
            height: 480,
            fps: None,
            process_size: None,
            timeout: Duration::from_secs(2),
            buffers: 4,
        }
    }
}

/// What a device is and offers, before any format is set (for `vigil probe` and logs).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct DeviceDescription {
    pub path: String,
    /// The node the path resolves to (a by-id link names its /dev/videoN).
    pub node: String,
    pub driver: String,
    pub card: String,
    pub bus: String,
    /// Every pixel format the device offers (fourccs), vigil's or not.
    pub formats: Vec<String>,
    /// The subset vigil can convert, in the device's order.
    pub supported: Vec<String>,
}

/// A V4L2 camera streaming into grey frames.
pub struct V4l2Source {
    info: SourceInfo,
    device_name: String,
    layout: Layout,
    timeout: Duration,
    /// Declared before `_device` so the stream (STREAMOFF, munmap) goes first.
    stream: Option<MmapStream<'static>>,
    _device: Device,
    pool: FramePool,
    /// Full-size luma before the downscale, when a processing size is set.
    scratch: Vec<u8>,
    /// The current MJPG frame, copied out of the driver's buffer.
    jpeg: Vec<u8>,
    process_size: Option<(usize, usize)>,
    /// Extends the driver's 32-bit sequence to 64 bits across wrap-around.
    seq_high: u64,
    last_sequence: Option<u32>,
}

impl V4l2Source {
    /// Opens and configures the device and allocates its buffers; streaming starts with the
    /// first `next_frame`.
    pub fn open(options: &V4l2Options) -> Result<Self, SourceError> {
        Self::open_with_pool(options, FramePool::default())
    }

    /// As [`V4l2Source::open`], taking frames' buffers from `pool`.
    pub fn open_with_pool(options: &V4l2Options, pool: FramePool) -> Result<Self, SourceError> {
        let name = options.device.display().to_string();
        let (device, description) = open_capture_device(&options.device)?;
        let offered: Vec<PixelFormat> = description
            .supported
            .iter()
            .filter_map(|f| PixelFormat::from_fourcc(fourcc_bytes(f)))
            .collect();
        let wanted = choose_format(options.format, &offered).ok_or_else(|| {
            SourceError::Config(format!(
                "{name}: {} is not offered; the device offers {} (vigil converts GREY, YUYV, \
                 NV12, YU12, MJPG)",
                match options.format.pixel_format() {
                    Some(f) => f.name().to_string(),
                    None => "none of vigil's formats".to_string(),
                },
                list_or_none(&description.formats)
            ))
        })?;
        let layout = set_format(&device, &name, wanted, options)?;
        let fps = set_frame_rate(&device, &name, options.fps);
        let process_size = check_process_size(&name, &layout, options.process_size)?;
        let (out_w, out_h) = process_size.unwrap_or((layout.width, layout.height));
        let mut stream = MmapStream::with_buffers(&device, BufType::VideoCapture, options.buffers)
            .map_err(|e| device_error(&name, "allocating mmap buffers (VIDIOC_REQBUFS)", e))?;
        stream.set_timeout(options.timeout);
        tracing::info!(
            device = %name,
            driver = %description.driver,
            card = %description.card,
            format = layout.format.name(),
            width = layout.width,
            height = layout.height,
            bytesperline = layout.bytesperline,
            fps = %fps.map(|f| f.to_string()).unwrap_or_else(|| "unknown".into()),
            process_width = out_w,
            process_height = out_h,
            "V4L2 device opened; driver granted this format"
        );
        let info = SourceInfo {
            kind: SourceKind::V4l2,
            name: name.clone(),
            detail: format!(
                "driver {}, card {}, bus {}, node {}, bytesperline {}",
                description.driver,
                description.card,
                description.bus,
                description.node,
                layout.bytesperline
            ),
            format: layout.format.name().to_string(),
            width: out_w,
            height: out_h,
            fps,
        };
        Ok(V4l2Source {
            info,
            device_name: name,
            layout,
            timeout: options.timeout,
            stream: Some(stream),
            _device: device,
            pool,
            scratch: Vec::new(),
            jpeg: Vec::new(),
            process_size,
            seq_high: 0,
            last_sequence: None,
        })
    }

    /// The captured buffer geometry the driver granted (before any downscale).
    pub fn layout(&self) -> Layout {
        self.layout
    }
}

/// The driver's 32-bit buffer sequence extended to 64 bits: a jump backwards by more than
/// half the range is a wrap-around (after about 4.5 years at 30 fps), not a restart.
fn extend_sequence(high: &mut u64, last: &mut Option<u32>, sequence: u32) -> u64 {
    if let Some(prev) = *last {
        if sequence < prev && prev - sequence > u32::MAX / 2 {
            *high += 1 << 32;
        }
    }
    *last = Some(sequence);
    *high | u64::from(sequence)
}

/// Describes the device at `path` without configuring it.
pub fn describe(path: &Path) -> Result<DeviceDescription, SourceError> {
    open_capture_device(path).map(|(_, d)| d)
}

/// Opens `path` and checks that it is a video capture node that can stream.
fn open_capture_device(path: &Path) -> Result<(Device, DeviceDescription), SourceError> {
    let name = path.display().to_string();
    let device = Device::with_path(path).map_err(|e| open_error(&name, e))?;
    let caps = device.query_caps().map_err(|e| match e.raw_os_error() {
        // ENOTTY: the node answers no V4L2 ioctl at all (a tty, a plain file).
        Some(25) => {
            SourceError::Config(format!("{name}: not a V4L2 device (VIDIOC_QUERYCAP: {e})"))
        }
        _ => device_error(&name, "VIDIOC_QUERYCAP", e),
    })?;
    let flags = caps.capabilities;
    if !flags.contains(CapFlags::VIDEO_CAPTURE) {
        let what = if flags.contains(CapFlags::VIDEO_CAPTURE_MPLANE) {
            "a multi-planar capture device, which vigil does not support".to_string()
        } else {
            format!(
                "not a video capture device (capabilities: {})",
                cap_names(flags)
            )
        };
        return Err(SourceError::Config(format!(
            "{name}: {what}; driver {}, card {}",
            caps.driver, caps.card
        )));
    }
    if !flags.contains(CapFlags::STREAMING) {
        return Err(SourceError::Config(format!(
            "{name}: the device cannot stream (no V4L2_CAP_STREAMING; read() only), driver {}",
            caps.driver
        )));
    }
    let formats = device
        .enum_formats()
        .map_err(|e| device_error(&name, "VIDIOC_ENUM_FMT", e))?
        .into_iter()
        .map(|d| fourcc_text(d.fourcc))
        .collect::<Vec<_>>();
    let supported = formats
        .iter()
        .filter(|f| PixelFormat::from_fourcc(fourcc_bytes(f)).is_some())
        .cloned()
        .collect();
    let node = std::fs::canonicalize(path)
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| name.clone());
    let description = DeviceDescription {
        path: name,
        node,
        driver: caps.driver,
        card: caps.card,
        bus: caps.bus,
        formats,
        supported,
    };
    Ok((device, description))
}

fn choose_format(request: FormatRequest, offered: &[PixelFormat]) -> Option<PixelFormat> {
    match request.pixel_format() {
        Some(f) => offered.contains(&f).then_some(f),
        None => PixelFormat::PREFERENCE
            .into_iter()
            .find(|f| offered.contains(f)),
    }
}

/// VIDIOC_S_FMT, then reads back what the driver granted: it may round the size (vivid
/// snaps to its list), pad the rows, or even substitute another format.
fn set_format(
    device: &Device,
    name: &str,
    wanted: PixelFormat,
    options: &V4l2Options,
) -> Result<Layout, SourceError> {
    let request = Format::new(options.width, options.height, FourCC::new(&wanted.fourcc()));
    let granted = device
        .set_format(&request)
        .map_err(|e| device_error(name, "VIDIOC_S_FMT", e))?;
    let format = PixelFormat::from_fourcc(granted.fourcc.repr).ok_or_else(|| {
        SourceError::Config(format!(
            "{name}: asked for {}, the driver granted {}, which vigil cannot convert",
            wanted.name(),
            fourcc_text(granted.fourcc)
        ))
    })?;
    if format != wanted || (granted.width, granted.height) != (options.width, options.height) {
        tracing::warn!(
            device = name,
            requested = %format_args!("{} {}x{}", wanted.name(), options.width, options.height),
            granted = %format_args!("{} {}x{}", format.name(), granted.width, granted.height),
            "the driver granted another format than requested"
        );
    }
    if granted.width == 0 || granted.height == 0 {
        return Err(SourceError::Config(format!(
            "{name}: the driver granted an empty size {}x{}",
            granted.width, granted.height
        )));
    }
    Ok(Layout {
        format,
        width: granted.width as usize,
        height: granted.height as usize,
        bytesperline: granted.stride as usize,
    })
}

/// VIDIOC_S_PARM with the requested rate, then the rate in effect. A driver that cannot set
/// it (or report it) is not an error: the camera streams at whatever it does.
fn set_frame_rate(device: &Device, name: &str, fps: Option<Rational>) -> Option<Rational> {
    if let Some(fps) = fps.filter(|f| f.num > 0 && f.den > 0) {
        // timeperframe is the inverse of the rate.
        let params = Parameters::new(Fraction::new(fps.den, fps.num));
        if let Err(e) = device.set_params(&params) {
            tracing::warn!(device = name, error = %e, "VIDIOC_S_PARM failed; keeping the driver's rate");
        }
    }
    match device.params() {
        Ok(p) if p.interval.numerator > 0 && p.interval.denominator > 0 => {
            Some(Rational::new(p.interval.denominator, p.interval.numerator))
        }
        Ok(_) => None,
        Err(e) => {
            tracing::debug!(device = name, error = %e, "VIDIOC_G_PARM failed");
            None
        }
    }
}

fn check_process_size(
    name: &str,
    layout: &Layout,
    size: Option<(usize, usize)>,
) -> Result<Option<(usize, usize)>, SourceError> {
    match size {
        None => Ok(None),
        Some((w, h)) if (w, h) == (layout.width, layout.height) => Ok(None),
        Some((w, h)) if w > 0 && h > 0 && w <= layout.width && h <= layout.height => {
            Ok(Some((w, h)))
        }
        Some((w, h)) => Err(SourceError::Config(format!(
            "{name}: processing size {w}x{h} must be non-empty and no larger than the captured \
             {}x{}",
            layout.width, layout.height
        ))),
    }
}

impl FrameSource for V4l2Source {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        let stream = self.stream.as_mut().ok_or_else(|| SourceError::Device {
            device: self.device_name.clone(),
            message: "the stream was closed after an earlier failure".into(),
            source: None,
        })?;
        let (buf, meta) = match stream.next() {
            Ok((buf, meta)) => (buf, *meta),
            Err(e) => return Err(self.stream_error(e)),
        };
        let seq = extend_sequence(&mut self.seq_high, &mut self.last_sequence, meta.sequence);
        let used = used_bytes(&self.layout, buf.len(), &meta);
        if meta.flags.contains(BufFlags::ERROR) {
            // vivid's inject_v4l2_buf_flag_error, or a real camera's transfer error: the
            // buffer is delivered but its contents cannot be trusted.
            return Err(SourceError::CorruptFrame {
                seq,
                reason: "the driver flagged the buffer as erroneous (V4L2_BUF_FLAG_ERROR)".into(),
            });
        }
        let timestamp = buffer_timestamp(&meta);
        let mut src = &buf[..used];
        if self.layout.format == PixelFormat::Mjpg {
            // Copy the (small) JPEG out before the slow decode: v4l2loopback's writer does
            // not wait for readers and may refill a buffer the reader still holds.
            self.jpeg.clear();
            self.jpeg.extend_from_slice(src);
            src = &self.jpeg;
        }
        let (w, h) = (self.layout.width, self.layout.height);
        let frame = match self.process_size {
            None => {
                let mut out = self.pool.take(w * h);
                convert::to_luma(&self.layout, src, out.as_mut_slice())
                    .map_err(|e| corrupt(seq, e))?;
                Frame::new(out, w, h, w, seq, timestamp)?
            }
            Some((pw, ph)) => {
                self.scratch.resize(w * h, 0);
                convert::to_luma(&self.layout, src, &mut self.scratch)
                    .map_err(|e| corrupt(seq, e))?;
                let mut out = self.pool.take(pw * ph);
                convert::box_downscale(&self.scratch, w, h, out.as_mut_slice(), pw, ph);
                Frame::new(out, pw, ph, pw, seq, timestamp)?
            }
        };
        Ok(Some(frame))
    }
}

impl V4l2Source {
    fn stream_error(&mut self, e: io::Error) -> SourceError {
        match e.kind() {
            io::ErrorKind::TimedOut => SourceError::Timeout {
                device: self.device_name.clone(),
                timeout_ms: self.timeout.as_millis() as u64,
            },
            // A signal interrupted poll(): nothing is wrong, the caller asks again.
            io::ErrorKind::Interrupted => SourceError::Timeout {
                device: self.device_name.clone(),
                timeout_ms: 0,
            },
            _ => {
                // The stream cannot be trusted after a failed QBUF/DQBUF/STREAMON: close
                // it now so the device is released before the caller reopens it.
                close_stream(&self.device_name, self.stream.take());
                device_error(&self.device_name, "streaming (VIDIOC_QBUF/DQBUF)", e)
            }
        }
    }
}

impl Drop for V4l2Source {
    fn drop(&mut self) {
        close_stream(&self.device_name, self.stream.take());
    }
}

/// Stops and unmaps a stream. The v4l crate panics in its Drop when STREAMOFF or
/// REQBUFS(0) fail with anything but ENODEV; a dying device must not take the daemon with
/// it, so the stream is stopped here first and its drop is fenced.
fn close_stream(name: &str, stream: Option<MmapStream<'static>>) {
    let Some(mut stream) = stream else { return };
    if let Err(e) = stream.stop() {
        tracing::debug!(device = name, error = %e, "VIDIOC_STREAMOFF failed");
    }
    if catch_unwind(AssertUnwindSafe(move || drop(stream))).is_err() {
        tracing::warn!(device = name, "releasing the mmap buffers failed");
    }
}

/// The bytes of the buffer the frame occupies. Drivers should set `bytesused`, but some
/// leave it 0 for raw formats (older v4l2loopback, some capture cards): a raw frame is then
/// taken as the whole image, while a 0-byte MJPG buffer stays empty and is reported corrupt.
fn used_bytes(layout: &Layout, mapped: usize, meta: &Metadata) -> usize {
    let used = meta.bytesused as usize;
    if used == 0 && layout.format != PixelFormat::Mjpg {
        mapped
    } else {
        used.min(mapped)
    }
}

/// V4L2 stamps buffers on CLOCK_MONOTONIC (`V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC`); the wall
/// time is derived from it by the current offset between the two clocks. A buffer without a
/// monotonic stamp gets the time it was dequeued.
fn buffer_timestamp(meta: &Metadata) -> Timestamp {
    const TIMESTAMP_MASK: u32 = 0x0000_e000;
    const TIMESTAMP_MONOTONIC: u32 = 0x0000_2000;
    let now = Timestamp::now();
    let monotonic = meta.flags.bits() & TIMESTAMP_MASK == TIMESTAMP_MONOTONIC;
    let (sec, usec) = (meta.timestamp.sec, meta.timestamp.usec);
    if !monotonic || sec < 0 || usec < 0 || (sec == 0 && usec == 0) {
        return now;
    }
    let mono = Duration::new(sec as u64, 0) + Duration::from_micros(usec as u64);
    let age = now.mono.saturating_sub(mono);
    Timestamp {
        mono,
        wall: now.wall.checked_sub(age).unwrap_or(SystemTime::UNIX_EPOCH),
    }
}

fn corrupt(seq: u64, e: convert::ConvertError) -> SourceError {
    SourceError::CorruptFrame {
        seq,
        reason: e.to_string(),
    }
}

fn open_error(name: &str, e: io::Error) -> SourceError {
    let message = match e.kind() {
        io::ErrorKind::NotFound => "no such device (not plugged in, or the path is wrong)".into(),
        io::ErrorKind::PermissionDenied => format!(
            "permission denied opening it for read/write (is the user in the device's group, \
             usually `video`? {})",
            owner_hint(Path::new(name))
        ),
        _ => format!("cannot open: {e}"),
    };
    SourceError::Device {
        device: name.to_string(),
        message,
        source: Some(e),
    }
}

fn owner_hint(path: &Path) -> String {
    use std::os::unix::fs::MetadataExt;
    match std::fs::metadata(path) {
        Ok(m) => format!(
            "mode {:o}, uid {}, gid {}",
            m.mode() & 0o7777,
            m.uid(),
            m.gid()
        ),
        Err(_) => "its owner is unknown".into(),
    }
}

fn device_error(name: &str, what: &str, e: io::Error) -> SourceError {
    let hint = match e.raw_os_error() {
        Some(19) => " (device gone: unplugged or disconnected)",
        Some(5) => " (I/O error in the driver)",
        _ => "",
    };
    SourceError::Device {
        device: name.to_string(),
        message: format!("{what}: {e}{hint}"),
        source: Some(e),
    }
}

fn fourcc_text(fourcc: FourCC) -> String {
    String::from_utf8_lossy(&fourcc.repr).trim_end().to_string()
}

fn fourcc_bytes(text: &str) -> [u8; 4] {
    let mut out = [b' '; 4];
    for (o, b) in out.iter_mut().zip(text.bytes()) {
        *o = b;
    }
    out
}

fn list_or_none(formats: &[String]) -> String {
    if formats.is_empty() {
        "no formats".into()
    } else {
        formats.join(", ")
    }
}

fn cap_names(flags: CapFlags) -> String {
    let named = [
        (CapFlags::VIDEO_OUTPUT, "video output"),
        (CapFlags::VBI_CAPTURE, "VBI capture"),
        (CapFlags::SLICED_VBI_CAPTURE, "sliced VBI capture"),
        (CapFlags::TUNER, "tuner"),
        (CapFlags::RADIO, "radio"),
        (CapFlags::SDR_CAPTURE, "SDR capture"),
        (CapFlags::META_CAPTURE, "metadata capture"),
        (CapFlags::TOUCH, "touch"),
        (CapFlags::VIDEO_M2M, "memory-to-memory"),
    ];
    let names: Vec<&str> = named
        .iter()
        .filter(|(f, _)| flags.contains(*f))
        .map(|(_, n)| *n)
        .collect();
    if names.is_empty() {
        format!("{:#x}", flags.bits())
    } else {
        names.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_prefers_grey_then_yuyv_then_420_then_mjpg() {
        use PixelFormat::*;
        assert_eq!(
            choose_format(FormatRequest::Auto, &[Mjpg, Yuyv, Grey]),
            Some(Grey)
        );
        assert_eq!(
            choose_format(FormatRequest::Auto, &[Mjpg, Yu12, Yuyv]),
            Some(Yuyv)
        );
        assert_eq!(
            choose_format(FormatRequest::Auto, &[Mjpg, Yu12, Nv12]),
            Some(Nv12)
        );
        assert_eq!(choose_format(FormatRequest::Auto, &[Mjpg]), Some(Mjpg));
        assert_eq!(choose_format(FormatRequest::Auto, &[]), None);
        assert_eq!(
            choose_format(FormatRequest::Mjpg, &[Yuyv, Mjpg]),
            Some(Mjpg)
        );
        assert_eq!(choose_format(FormatRequest::Nv12, &[Yuyv]), None);
    }

    #[test]
    fn format_request_parses_names() {
        assert_eq!("auto".parse::<FormatRequest>(), Ok(FormatRequest::Auto));
        assert_eq!("mjpeg".parse::<FormatRequest>(), Ok(FormatRequest::Mjpg));
        assert_eq!("I420".parse::<FormatRequest>(), Ok(FormatRequest::Yu12));
        assert!(
            "RGB3"
                .parse::<FormatRequest>()
                .unwrap_err()
                .contains("RGB3")
        );
    }

    #[test]
    fn missing_device_is_a_device_error_naming_the_path() {
        let err = V4l2Source::open(&V4l2Options::new("/dev/vigil-no-such-video"))
            .err()
            .expect("opening a missing path fails");
        let text = err.to_string();
        assert!(matches!(err, SourceError::Device { .. }), "{err:?}");
        assert!(text.contains("/dev/vigil-no-such-video"), "{text}");
        assert!(text.contains("no such device"), "{text}");
    }

    #[test]
    fn a_non_v4l2_node_is_a_config_error() {
        let err = describe(Path::new("/dev/null")).unwrap_err();
        assert!(matches!(err, SourceError::Config(_)), "{err:?}");
        assert!(err.to_string().contains("not a V4L2 device"), "{err}");
    }

    #[test]
    fn sequence_extends_across_wraparound() {
        let mut s = SeqOnly::default();
        assert_eq!(s.seq(u32::MAX - 1), u64::from(u32::MAX - 1));
        assert_eq!(s.seq(u32::MAX), u64::from(u32::MAX));
        assert_eq!(s.seq(0), 1 << 32);
        assert_eq!(s.seq(1), (1 << 32) + 1);
    }

    /// The sequence arithmetic of `V4l2Source::frame_seq`, without a device.
    #[derive(Default)]
    struct SeqOnly {
        high: u64,
        last: Option<u32>,
    }

    impl SeqOnly {
        fn seq(&mut self, sequence: u32) -> u64 {
            extend_sequence(&mut self.high, &mut self.last, sequence)
        }
    }
}
