//! A source with injected faults, to exercise the daemon's reconnect path without
//! unplugging a camera: `faulty:PLAN:INNER`, e.g.
//! `faulty:error@30,stall@60+2500,disconnect@90+1500:synthetic:car-crossing`.
//!
//! PLAN is a comma-separated list of faults, each at a count of frames delivered (counted
//! across reopens, so every fault fires once):
//! - `error@N`: the Nth `next_frame` fails as a device error (the source must be reopened).
//! - `stall@N+MS`: the Nth `next_frame` delivers nothing for MS ms, then reports a timeout.
//! - `disconnect@N+MS`: the Nth `next_frame` fails and reopening fails for MS ms, as an
//!   unplugged camera does until it is plugged back in.

use std::fmt;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::source::SourceFactory;
use crate::frame::Frame;
use crate::source::{FrameSource, SourceError, SourceInfo};

/// One injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    Error { at: u64 },
    Stall { at: u64, ms: u64 },
    Disconnect { at: u64, ms: u64 },
}

impl Fault {
    fn at(self) -> u64 {
        match self {
            Fault::Error { at } | Fault::Stall { at, .. } | Fault::Disconnect { at, .. } => at,
        }
    }
}

/// The faults to inject, in order of firing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaultPlan {
    pub faults: Vec<Fault>,
}

impl FaultPlan {
    pub fn parse(text: &str) -> Result<FaultPlan, String> {
        let mut faults = Vec::new();
        for item in text.split(',').filter(|s| !s.is_empty()) {
            let bad = || format!("fault {item:?}: expected error@N, stall@N+MS or disconnect@N+MS");
            let (name, rest) = item.split_once('@').ok_or_else(bad)?;
            let (at, ms) = match rest.split_once('+') {
                Some((a, m)) => (a, Some(m.parse::<u64>().map_err(|_| bad())?)),
                None => (rest, None),
            };
            let at = at.parse::<u64>().map_err(|_| bad())?;
            faults.push(match (name, ms) {
                ("error", None) => Fault::Error { at },
                ("stall", Some(ms)) => Fault::Stall { at, ms },
                ("disconnect", Some(ms)) => Fault::Disconnect { at, ms },
                _ => return Err(bad()),
            });
        }
        if faults.is_empty() {
            return Err("empty fault plan".into());
        }
        faults.sort_by_key(|f| f.at());
        Ok(FaultPlan { faults })
    }
}

impl fmt::Display for FaultPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, fault) in self.faults.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            match fault {
                Fault::Error { at } => write!(f, "error@{at}")?,
                Fault::Stall { at, ms } => write!(f, "stall@{at}+{ms}")?,
                Fault::Disconnect { at, ms } => write!(f, "disconnect@{at}+{ms}")?,
            }
        }
        Ok(())
    }
}

#[derive(Debug)]
struct FaultState {
    plan: FaultPlan,
    next: usize,
    /// `next_frame` calls so far, across reopens.
    calls: u64,
    unplugged_until: Option<Instant>,
}

type SharedState = Arc<Mutex<FaultState>>;

fn lock(state: &SharedState) -> MutexGuard<'_, FaultState> {
    state.lock().unwrap_or_else(|p| p.into_inner())
}

/// Opens the inner source unless a `disconnect` is in force.
pub struct FaultyFactory {
    inner: Box<dyn SourceFactory>,
    state: SharedState,
    plan_text: String,
}

impl FaultyFactory {
    pub fn new(plan: FaultPlan, inner: Box<dyn SourceFactory>) -> FaultyFactory {
        FaultyFactory {
            plan_text: plan.to_string(),
            inner,
            state: Arc::new(Mutex::new(FaultState {
                plan,
                next: 0,
                calls: 0,
                unplugged_until: None,
            })),
        }
    }
}

impl SourceFactory for FaultyFactory {
    fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError> {
        if let Some(until) = lock(&self.state).unplugged_until {
            if Instant::now() < until {
                return Err(injected("unplugged (injected disconnect)"));
            }
        }
        let inner = self.inner.open()?;
        Ok(Box::new(FaultySource {
            inner,
            state: Arc::clone(&self.state),
        }))
    }

    fn describe(&self) -> String {
        format!("faulty:{}:{}", self.plan_text, self.inner.describe())
    }
}

fn injected(message: &str) -> SourceError {
    SourceError::Device {
        device: "faulty".into(),
        message: message.into(),
        source: None,
    }
}

struct FaultySource {
    inner: Box<dyn FrameSource>,
    state: SharedState,
}

impl FrameSource for FaultySource {
    fn info(&self) -> &SourceInfo {
        self.inner.info()
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        let fault = {
            let mut s = lock(&self.state);
            s.calls += 1;
            let calls = s.calls;
            let due = s
                .plan
                .faults
                .get(s.next)
                .copied()
                .filter(|f| f.at() <= calls);
            if due.is_some() {
                s.next += 1;
            }
            if let Some(Fault::Disconnect { ms, .. }) = due {
                s.unplugged_until = Some(Instant::now() + Duration::from_millis(ms));
            }
            due
        };
        match fault {
            None => self.inner.next_frame(),
            Some(Fault::Error { .. }) => Err(injected("I/O error (injected)")),
            Some(Fault::Disconnect { .. }) => {
                Err(injected("device vanished (injected disconnect)"))
            }
            Some(Fault::Stall { ms, .. }) => {
                std::thread::sleep(Duration::from_millis(ms));
                Err(SourceError::Timeout {
                    device: "faulty".into(),
                    timeout_ms: ms,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{Rational, SourceKind};

    struct Counting {
        info: SourceInfo,
        seq: u64,
    }

    impl FrameSource for Counting {
        fn info(&self) -> &SourceInfo {
            &self.info
        }
        fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
            self.seq += 1;
            Ok(Some(Frame::from_vec(2, 2, vec![0; 4], self.seq)?))
        }
    }

    struct CountingFactory;

    impl SourceFactory for CountingFactory {
        fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError> {
            Ok(Box::new(Counting {
                info: SourceInfo {
                    kind: SourceKind::Synthetic,
                    name: "counting".into(),
                    detail: String::new(),
                    format: "GREY".into(),
                    width: 2,
                    height: 2,
                    fps: Some(Rational::new(30, 1)),
                },
                seq: 0,
            }))
        }
        fn describe(&self) -> String {
            "counting".into()
        }
    }

    #[test]
    fn plan_round_trips_and_rejects_junk() {
        let p = FaultPlan::parse("stall@5+100,error@2,disconnect@9+50").unwrap();
        assert_eq!(p.to_string(), "error@2,stall@5+100,disconnect@9+50");
        for bad in ["", "error", "error@x", "stall@3", "error@3+5", "melt@3"] {
            assert!(FaultPlan::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn faults_fire_once_in_order() {
        let plan = FaultPlan::parse("error@2,stall@3+1,disconnect@4+60000").unwrap();
        let mut f = FaultyFactory::new(plan, Box::new(CountingFactory));
        let mut s = f.open().unwrap();
        assert!(s.next_frame().unwrap().is_some());
        assert!(matches!(s.next_frame(), Err(SourceError::Device { .. })));
        let mut s = f.open().unwrap();
        assert!(matches!(s.next_frame(), Err(SourceError::Timeout { .. })));
        assert!(matches!(s.next_frame(), Err(SourceError::Device { .. })));
        assert!(f.open().is_err(), "unplugged for a minute");
    }
}
