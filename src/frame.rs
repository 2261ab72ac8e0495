//! The grey frame and the buffer pool that keeps the steady state free of allocations.
//!
//! vigil works on luma only: the paper's method (temporal differencing, shape features,
//! template correlation) needs intensity and nothing else, and a single 8-bit plane is a
//! third of the memory traffic of YUV 4:2:0 and a twelfth of RGBA.

use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

/// When a frame was captured: a monotonic instant (for latency and rates) and the wall-clock
/// time (for the API's RFC 3339 timestamps).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timestamp {
    /// Time on `CLOCK_MONOTONIC` (the clock V4L2 stamps its buffers with), or, for offline
    /// sources that are not paced, the frame's position in the stream (`seq / fps`).
    pub mono: Duration,
    /// Wall-clock time of capture.
    pub wall: SystemTime,
}

impl Timestamp {
    /// A timestamp `offset` into a stream that started at the Unix epoch: deterministic, for
    /// offline sources and tests.
    pub fn from_stream_offset(offset: Duration) -> Self {
        Timestamp {
            mono: offset,
            wall: SystemTime::UNIX_EPOCH + offset,
        }
    }

    /// Now, on `CLOCK_MONOTONIC` and the wall clock.
    pub fn now() -> Self {
        let ts = rustix::time::clock_gettime(rustix::time::ClockId::Monotonic);
        Timestamp {
            mono: Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32),
            wall: SystemTime::now(),
        }
    }
}

/// A pool of byte buffers. Frames borrow a buffer from it and give it back when dropped,
/// so once the pipeline has warmed up no frame allocates. The pool keeps at most
/// `max_idle` idle buffers; in flight there are as many as the bounded channels allow.
#[derive(Clone)]
pub struct FramePool {
    inner: Arc<PoolInner>,
}

struct PoolInner {
    idle: Mutex<Vec<Vec<u8>>>,
    max_idle: usize,
}

impl FramePool {
    /// A pool that keeps up to `max_idle` idle buffers.
    pub fn new(max_idle: usize) -> Self {
        FramePool {
            inner: Arc::new(PoolInner {
                idle: Mutex::new(Vec::with_capacity(max_idle)),
                max_idle,
            }),
        }
    }

    /// A buffer of exactly `len` bytes (contents unspecified: the caller overwrites them).
    /// Reuses an idle buffer when there is one.
    pub fn take(&self, len: usize) -> PooledBuf {
        let reused = self
            .inner
            .idle
            .lock()
            .map(|mut idle| idle.pop())
            .unwrap_or(None);
        let mut data = reused.unwrap_or_default();
        data.resize(len, 0);
        PooledBuf {
            data,
            pool: Some(Arc::clone(&self.inner)),
        }
    }

    /// Idle buffers held right now.
    pub fn idle(&self) -> usize {
        self.inner.idle.lock().map(|idle| idle.len()).unwrap_or(0)
    }
}

impl Default for FramePool {
    fn default() -> Self {
        FramePool::new(8)
    }
}

/// A byte buffer that returns to its [`FramePool`] when dropped.
pub struct PooledBuf {
    data: Vec<u8>,
    pool: Option<Arc<PoolInner>>,
}

impl PooledBuf {
    /// A buffer that belongs to no pool (tests, one-off frames).
    pub fn unpooled(data: Vec<u8>) -> Self {
        PooledBuf { data, pool: None }
    }

    pub fn as_slice(&self) -> &[u8] {
        &self.data
    }

    pub fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.data
    }

    pub fn len(&self) -> usize {
        self.data.len()
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

impl Drop for PooledBuf {
    fn drop(&mut self) {
        if let Some(pool) = self.pool.take() {
            if let Ok(mut idle) = pool.idle.lock() {
                if idle.len() < pool.max_idle {
                    idle.push(std::mem::take(&mut self.data));
                }
            }
        }
    }
}

/// Why a buffer cannot be a frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("empty frame ({width}x{height})")]
    Empty { width: usize, height: usize },
    #[error("stride {stride} is less than width {width}")]
    Stride { stride: usize, width: usize },
    #[error(
        "buffer of {len} bytes is too small for {width}x{height} with stride {stride} (needs {needed})"
    )]
    TooSmall {
        len: usize,
        width: usize,
        height: usize,
        stride: usize,
        needed: usize,
    },
}

/// One 8-bit grey (luma) image: `height` rows of `width` pixels, rows `stride` bytes apart.
pub struct Frame {
    buf: PooledBuf,
    width: usize,
    height: usize,
    stride: usize,
    seq: u64,
    timestamp: Timestamp,
}

impl Frame {
    /// A frame over `buf`. `seq` is the source's frame counter (0-based, increasing; a gap
    /// means frames were lost before the frame reached vigil).
    pub fn new(
        buf: PooledBuf,
        width: usize,
        height: usize,
        stride: usize,
        seq: u64,
        timestamp: Timestamp,
    ) -> Result<Self, FrameError> {
        if width == 0 || height == 0 {
            return Err(FrameError::Empty { width, height });
        }
        if stride < width {
            return Err(FrameError::Stride { stride, width });
        }
        let needed = stride * (height - 1) + width;
        if buf.len() < needed {
            return Err(FrameError::TooSmall {
                len: buf.len(),
                width,
                height,
                stride,
                needed,
            });
        }
        Ok(Frame {
            buf,
            width,
            height,
            stride,
            seq,
            timestamp,
        })
    }

    /// A tightly packed frame from a vector (tests and tools), stamped `seq / 15 fps` into
    /// a stream.
    pub fn from_vec(
        width: usize,
        height: usize,
        data: Vec<u8>,
        seq: u64,
    ) -> Result<Self, FrameError> {
        let ts = Timestamp::from_stream_offset(Duration::from_secs_f64(seq as f64 / 15.0));
        Frame::new(PooledBuf::unpooled(data), width, height, width, seq, ts)
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn stride(&self) -> usize {
        self.stride
    }

    pub fn seq(&self) -> u64 {
        self.seq
    }

    pub fn timestamp(&self) -> Timestamp {
        self.timestamp
    }

    /// The whole buffer, rows `stride` apart.
    pub fn data(&self) -> &[u8] {
        self.buf.as_slice()
    }

    /// Row `y` (`width` pixels).
    pub fn row(&self, y: usize) -> &[u8] {
        let start = y * self.stride;
        &self.buf.as_slice()[start..start + self.width]
    }

    /// Mutable row `y` (`width` pixels), for sources filling a frame in place.
    pub fn row_mut(&mut self, y: usize) -> &mut [u8] {
        let start = y * self.stride;
        let width = self.width;
        &mut self.buf.as_mut_slice()[start..start + width]
    }

    /// Pixel at column `x`, row `y`.
    pub fn pixel(&self, x: usize, y: usize) -> u8 {
        self.buf.as_slice()[y * self.stride + x]
    }

    /// Gives back the buffer (to re-stamp a frame without copying it).
    pub fn into_buf(self) -> PooledBuf {
        self.buf
    }

    /// The pixels as one packed `width * height` vector (copies when `stride > width`).
    pub fn to_packed(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.width * self.height);
        for y in 0..self.height {
            out.extend_from_slice(self.row(y));
        }
        out
    }
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Frame")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("stride", &self.stride)
            .field("seq", &self.seq)
            .field("timestamp", &self.timestamp)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pool_reuses_buffers() {
        let pool = FramePool::new(2);
        let a = pool.take(100);
        let ptr = a.as_slice().as_ptr();
        drop(a);
        assert_eq!(pool.idle(), 1);
        let b = pool.take(100);
        assert_eq!(
            b.as_slice().as_ptr(),
            ptr,
            "the idle buffer is handed out again"
        );
        assert_eq!(pool.idle(), 0);
    }

    #[test]
    fn pool_keeps_at_most_max_idle() {
        let pool = FramePool::new(2);
        let bufs: Vec<_> = (0..5).map(|_| pool.take(10)).collect();
        drop(bufs);
        assert_eq!(pool.idle(), 2);
    }

    #[test]
    fn frame_checks_geometry() {
        assert_eq!(
            Frame::from_vec(0, 4, vec![], 0).unwrap_err(),
            FrameError::Empty {
                width: 0,
                height: 4
            }
        );
        assert!(matches!(
            Frame::from_vec(4, 4, vec![0; 15], 0).unwrap_err(),
            FrameError::TooSmall { needed: 16, .. }
        ));
        let buf = PooledBuf::unpooled((0..12).collect());
        let f = Frame::new(
            buf,
            3,
            2,
            6,
            7,
            Timestamp::from_stream_offset(Duration::ZERO),
        )
        .unwrap();
        assert_eq!(f.row(1), &[6, 7, 8]);
        assert_eq!(f.pixel(2, 1), 8);
        assert_eq!(f.to_packed(), vec![0, 1, 2, 6, 7, 8]);
        assert_eq!(f.seq(), 7);
    }
}
