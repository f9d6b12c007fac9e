//! Unit tests of the stamp choice: auto's rule, the hold, and the order kept.

use super::*;
use crate::Pose;

const MS: i64 = 1_000_000;

fn a(stamp: i64) -> Event {
    Event::PoseA { stamp_ns: stamp, pose: Pose::default() }
}

fn b(stamp: i64) -> Event {
    Event::PoseB { stamp_ns: stamp, pose: Pose::default() }
}

fn restamper(choice: StampChoice) -> Restamper {
    Restamper::new("t.mcap".into(), choice, ["/cf1/pose".into(), "/cf2/pose".into(), "/catenary/setpoint".into()])
}

/// Every event through `r` in order, with its log time; what comes out.
fn run(r: &mut Restamper, events: impl IntoIterator<Item = (Event, i64)>) -> Vec<Event> {
    let mut out = Vec::new();
    for (e, log) in events {
        out.extend(r.pass(e, log));
        while let Some(e) = r.pop() {
            out.push(e);
        }
    }
    r.end();
    while let Some(e) = r.pop() {
        out.push(e);
    }
    out
}

fn stamps(events: &[Event]) -> Vec<(char, i64)> {
    events
        .iter()
        .map(|e| match e {
            Event::PoseA { stamp_ns, .. } => ('a', *stamp_ns / MS),
            Event::PoseB { stamp_ns, .. } => ('b', *stamp_ns / MS),
            _ => ('?', 0),
        })
        .collect()
}

/// A's header stamps zero, B's real; log time 10 ms a step, B 1 ms after A.
fn zeroed_a(n: i64) -> Vec<(Event, i64)> {
    (0..n).flat_map(|k| [(a(0), 10 * k * MS), (b(10 * k * MS + MS), 10 * k * MS + MS)]).collect()
}

#[test]
fn auto_puts_a_stream_whose_header_stamps_do_not_advance_on_its_log_times() {
    let mut r = restamper(StampChoice::Auto);
    let out = run(&mut r, zeroed_a(20));
    // In the order they came, A on its log times, B on its header stamps.
    let want: Vec<(char, i64)> = (0..20).flat_map(|k| [('a', 10 * k), ('b', 10 * k + 1)]).collect();
    assert_eq!(stamps(&out), want);
    let report = r.report();
    assert_eq!(report.len(), 2, "no setpoint stream: not reported");
    assert_eq!((report[0].stream, report[0].used, report[0].probed, report[0].stuck, report[0].log_advances), ("pose_a", StampKind::Log, 8, 8, 7));
    assert_eq!((report[1].stream, report[1].used, report[1].stuck), ("pose_b", StampKind::Header, 0));
    assert!(report[0].seen().starts_with("8 of the first 8 header stamps"), "{}", report[0].seen());
}

#[test]
fn header_and_log_are_taken_as_asked() {
    let mut r = restamper(StampChoice::Header);
    let out = run(&mut r, zeroed_a(3));
    assert_eq!(stamps(&out), vec![('a', 0), ('b', 1), ('a', 0), ('b', 11), ('a', 0), ('b', 21)]);
    // Header kept, but what was seen is reported (for the warning's hint).
    let seen = &r.report()[0];
    assert_eq!(seen.used, StampKind::Header);
    assert_eq!((seen.probed, seen.stuck), (3, 3));
    assert!(seen.header_stuck());
    let mut r = restamper(StampChoice::Log);
    let out = run(&mut r, [(a(5 * MS), 7 * MS), (b(5 * MS), 9 * MS)]);
    assert_eq!(stamps(&out), vec![('a', 7), ('b', 9)]);
}

#[test]
fn a_constant_stamp_and_a_short_stream_are_decided_at_the_end() {
    // A constant non-zero header stamp: 3 of 4 repeat the one before.
    let mut r = restamper(StampChoice::Auto);
    let events: Vec<(Event, i64)> = (0..4).map(|k| (a(42 * MS), k * 10 * MS)).collect();
    let out = run(&mut r, events);
    assert_eq!(stamps(&out), vec![('a', 0), ('a', 10), ('a', 20), ('a', 30)]);
    assert_eq!(r.report()[0].used, StampKind::Log);
    // Advancing header stamps stay, and so does a lone message.
    let mut r = restamper(StampChoice::Auto);
    let out = run(&mut r, [(a(MS), 50 * MS), (a(2 * MS), 60 * MS), (b(0), 70 * MS)]);
    assert_eq!(stamps(&out), vec![('a', 1), ('a', 2), ('b', 0)]);
    assert_eq!(r.report().iter().map(|s| s.used).collect::<Vec<_>>(), vec![StampKind::Header, StampKind::Header]);
    // Log times that do not advance either: nothing to gain, header kept.
    let mut r = restamper(StampChoice::Auto);
    run(&mut r, (0..10).map(|_| (a(0), 0)));
    assert_eq!(r.report()[0].used, StampKind::Header);
}

#[test]
fn a_rare_stream_holds_at_most_hold_max_events() {
    // B's first message, then only A (decided after 8): B is decided once
    // HOLD_MAX events wait behind it, and nothing is lost or reordered.
    let mut r = restamper(StampChoice::Auto);
    let mut events = vec![(b(MS), MS)];
    events.extend((0..HOLD_MAX as i64 + 100).map(|k| (a(k * MS + 2 * MS), k * MS + 2 * MS)));
    let mut out = Vec::new();
    let mut most_held = 0;
    for (e, log) in events {
        out.extend(r.pass(e, log));
        while let Some(e) = r.pop() {
            out.push(e);
        }
        most_held = most_held.max(r.held.len());
    }
    assert!(most_held <= HOLD_MAX + 1, "{most_held}");
    assert_eq!(out.len(), HOLD_MAX + 101);
    assert_eq!(stamps(&out[..2]), vec![('b', 1), ('a', 2)]);
}
