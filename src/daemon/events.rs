//! Events: a bounded in-memory ring for `/api/v1/events` and replay, and a broadcast for
//! live websocket clients.
//!
//! Every event gets its `seq` (1, 2, 3, ...) and its JSON (serialised once, for every
//! client) under the ring's lock, and is sent on the broadcast under the same lock. A
//! client that subscribes while holding that lock gets the ring's tail and a receiver that
//! starts right after it: replay then live, with no gap and no duplicate.
//!
//! Queue policy: the ring keeps the newest `ring` events (the oldest falls off). The
//! broadcast keeps `client_queue` events for all clients together; a client further behind
//! than that loses the oldest ones and is told how many (`{"type":"lagged","missed":N}`),
//! so a client that never reads costs a fixed amount of memory and never slows the sender.

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::SystemTime;

use serde::Serialize;
use tokio::sync::broadcast;

use super::state::rfc3339;
use crate::core::Event;
use crate::source::SourceInfo;

/// Version of the API's payloads.
pub const API_VERSION: u32 = 1;

/// Events the daemon reports besides the core's.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum SourceEvent {
    /// The source failed or stalled; the capture thread is reopening it.
    #[serde(rename = "source.lost")]
    Lost { input: String, error: String },
    /// The source is streaming again.
    #[serde(rename = "source.restored")]
    Restored {
        input: String,
        /// How long it was gone.
        downtime_ms: u64,
        /// Frames from this `frame_seq` on come from the reopened source.
        first_frame_seq: u64,
        format: String,
        width: usize,
        height: usize,
    },
}

impl SourceEvent {
    pub fn restored(
        input: &str,
        downtime_ms: u64,
        first_frame_seq: u64,
        info: &SourceInfo,
    ) -> SourceEvent {
        SourceEvent::Restored {
            input: input.to_string(),
            downtime_ms,
            first_frame_seq,
            format: info.format.clone(),
            width: info.width,
            height: info.height,
        }
    }
}

/// One published event: its number, type and JSON text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EventRecord {
    pub seq: u64,
    pub kind: String,
    pub json: String,
}

#[derive(Serialize)]
struct Envelope<'a, T: Serialize> {
    v: u32,
    seq: u64,
    time: String,
    #[serde(flatten)]
    body: &'a T,
}

struct Ring {
    events: VecDeque<Arc<EventRecord>>,
    capacity: usize,
    next_seq: u64,
    by_type: BTreeMap<String, u64>,
}

/// The ring and the broadcast.
pub struct EventHub {
    ring: Mutex<Ring>,
    live: broadcast::Sender<Arc<EventRecord>>,
}

/// What a subscriber gets: the events after its `since` still in the ring, and a receiver
/// for everything after those.
pub struct Subscription {
    pub replay: Vec<Arc<EventRecord>>,
    /// Events after `since` that had already fallen off the ring.
    pub missed: u64,
    pub live: broadcast::Receiver<Arc<EventRecord>>,
}

impl EventHub {
    pub fn new(ring: usize, client_queue: usize) -> EventHub {
        let (live, _) = broadcast::channel(client_queue.max(1));
        EventHub {
            ring: Mutex::new(Ring {
                events: VecDeque::with_capacity(ring.max(1)),
                capacity: ring.max(1),
                next_seq: 1,
                by_type: BTreeMap::new(),
            }),
            live,
        }
    }

    fn lock(&self) -> MutexGuard<'_, Ring> {
        // A panic while holding the lock leaves the ring consistent (every step is a
        // single push or pop), so a poisoned lock is still usable.
        self.ring.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Publishes a core event that happened at `time`.
    pub fn publish_core(&self, event: &Event, time: SystemTime) -> u64 {
        let kind = event_type(event);
        self.publish(kind, event, time)
    }

    /// Publishes a source event.
    pub fn publish_source(&self, event: &SourceEvent, time: SystemTime) -> u64 {
        let kind = match event {
            SourceEvent::Lost { .. } => "source.lost",
            SourceEvent::Restored { .. } => "source.restored",
        };
        self.publish(kind.to_string(), event, time)
    }

    fn publish<T: Serialize>(&self, kind: String, body: &T, time: SystemTime) -> u64 {
        let mut ring = self.lock();
        let seq = ring.next_seq;
        let json = serde_json::to_string(&Envelope {
            v: API_VERSION,
            seq,
            time: rfc3339(time),
            body,
        })
        .unwrap_or_else(|e| {
            format!(r#"{{"v":1,"seq":{seq},"type":"{kind}","error":"unserialisable: {e}"}}"#)
        });
        let record = Arc::new(EventRecord {
            seq,
            kind: kind.clone(),
            json,
        });
        ring.next_seq += 1;
        if ring.events.len() == ring.capacity {
            ring.events.pop_front();
        }
        ring.events.push_back(Arc::clone(&record));
        *ring.by_type.entry(kind).or_insert(0) += 1;
        // No receivers is fine: nobody is watching live.
        let _ = self.live.send(record);
        seq
    }

    /// Up to `limit` events with `seq > since`, oldest first.
    pub fn since(&self, since: u64, limit: usize) -> Vec<Arc<EventRecord>> {
        let ring = self.lock();
        let skip = ring.events.partition_point(|e| e.seq <= since);
        ring.events.iter().skip(skip).take(limit).cloned().collect()
    }

    /// Subscribes to live events; with `since`, first replays the ring's events after it.
    pub fn subscribe(&self, since: Option<u64>) -> Subscription {
        let ring = self.lock();
        let live = self.live.subscribe();
        let Some(since) = since else {
            return Subscription {
                replay: Vec::new(),
                missed: 0,
                live,
            };
        };
        let skip = ring.events.partition_point(|e| e.seq <= since);
        let replay: Vec<_> = ring.events.iter().skip(skip).cloned().collect();
        let first_kept = replay.first().map_or(ring.next_seq, |e| e.seq);
        Subscription {
            missed: first_kept.saturating_sub(since + 1),
            replay,
            live,
        }
    }

    /// The `seq` the next event will get.
    pub fn next_seq(&self) -> u64 {
        self.lock().next_seq
    }

    /// Events published so far, by type.
    pub fn counts_by_type(&self) -> BTreeMap<String, u64> {
        self.lock().by_type.clone()
    }
}

/// The `type` of a core event, as its JSON says it.
pub fn event_type(event: &Event) -> String {
    serde_json::to_value(&event.kind)
        .ok()
        .and_then(|v| v.get("type").and_then(|t| t.as_str().map(String::from)))
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::EventKind;

    fn ev() -> Event {
        Event {
            kind: EventKind::TargetLost,
            frame_seq: 3,
            target: None,
        }
    }

    #[test]
    fn seq_counts_from_one_and_ring_is_bounded() {
        let hub = EventHub::new(3, 8);
        for _ in 0..5 {
            hub.publish_core(&ev(), SystemTime::UNIX_EPOCH);
        }
        let all = hub.since(0, 100);
        assert_eq!(all.iter().map(|e| e.seq).collect::<Vec<_>>(), vec![3, 4, 5]);
        assert!(
            all[0].json.starts_with(
                r#"{"v":1,"seq":3,"time":"1970-01-01T00:00:00.000Z","type":"target.lost""#
            ),
            "{}",
            all[0].json
        );
        assert_eq!(hub.since(4, 100).len(), 1);
        assert_eq!(hub.since(0, 2).len(), 2);
        assert_eq!(hub.counts_by_type()["target.lost"], 5);
    }

    #[test]
    fn subscribe_replays_then_goes_live_without_gap() {
        let hub = EventHub::new(4, 8);
        for _ in 0..6 {
            hub.publish_core(&ev(), SystemTime::UNIX_EPOCH);
        }
        let mut sub = hub.subscribe(Some(1));
        // Events 2 fell off (ring holds 3..=6).
        assert_eq!(sub.missed, 1);
        assert_eq!(
            sub.replay.iter().map(|e| e.seq).collect::<Vec<_>>(),
            vec![3, 4, 5, 6]
        );
        hub.publish_core(&ev(), SystemTime::UNIX_EPOCH);
        assert_eq!(sub.live.try_recv().unwrap().seq, 7);
        let sub = hub.subscribe(Some(7));
        assert!(sub.replay.is_empty());
        assert_eq!(sub.missed, 0);
    }

    #[test]
    fn slow_receiver_lags_instead_of_growing() {
        let hub = EventHub::new(4, 2);
        let mut sub = hub.subscribe(None);
        for _ in 0..5 {
            hub.publish_core(&ev(), SystemTime::UNIX_EPOCH);
        }
        assert!(matches!(
            sub.live.try_recv(),
            Err(broadcast::error::TryRecvError::Lagged(3))
        ));
        assert_eq!(sub.live.try_recv().unwrap().seq, 4);
    }
}
