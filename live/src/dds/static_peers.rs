//! `ROS_STATIC_PEERS`: the peers catbench contacts itself. RustDDS 0.15
//! announces its participant (SPDP) by multicast and to the localhost SPDP
//! ports of participant indices 0–11, and has no list of unicast peers. The
//! relay fills that gap: a UDP socket bound on one of those localhost ports
//! (a free one, from the top) receives the participant's own announcements
//! and sends each on to every static peer's SPDP ports (participant indices
//! 0–31 of the domain; 12–31 for a loopback peer, whose lower ones RustDDS
//! reaches itself). A peer that hears an announcement answers the locators
//! it advertises, as for any participant, and discovery goes on from there.
//! Announcements of other participants of the host are not sent on (the
//! RTPS header's GUID prefix is not the participant's), nor is anything
//! sent anywhere but to the static peers.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// The participant indices RustDDS announces to on localhost (its `SPDP_LOCALHOST_PEER_COUNT`).
const LOCALHOST_INDICES: u16 = 12;
/// The participant indices of a static peer that are contacted.
const PEER_INDICES: u16 = 32;

/// The well-known SPDP unicast port of participant `index` on `domain` (RTPS 9.6.1.1).
pub fn spdp_port(domain: u16, index: u16) -> u16 {
    7400 + 250 * domain + 10 + 2 * index
}

/// Where each announcement goes: every static peer's SPDP ports.
pub fn destinations(domain: u16, peers: &[IpAddr]) -> Vec<SocketAddr> {
    let mut out = Vec::new();
    for &peer in peers {
        let first = if peer.is_loopback() { LOCALHOST_INDICES } else { 0 };
        out.extend((first..PEER_INDICES).map(|i| SocketAddr::new(peer, spdp_port(domain, i))));
    }
    out
}

/// Whether `datagram` is an RTPS message of the participant whose GUID prefix is `prefix`.
pub fn is_own_rtps(datagram: &[u8], prefix: &[u8]) -> bool {
    datagram.len() >= 20 && &datagram[..4] == b"RTPS" && &datagram[8..20] == prefix
}

/// The relay's thread; stops (and joins) when dropped.
pub struct StaticPeerRelay {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// The localhost port the relay listens on.
    pub port: u16,
}

impl Drop for StaticPeerRelay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Start relaying the announcements of the participant `prefix` on `domain`
/// to `peers`; `None` (with a warning) when no localhost SPDP port is free
/// or the thread cannot start.
pub fn start(domain: u16, prefix: [u8; 12], peers: &[IpAddr]) -> Option<StaticPeerRelay> {
    let listen = (0..LOCALHOST_INDICES).rev().find_map(|i| UdpSocket::bind((Ipv4Addr::LOCALHOST, spdp_port(domain, i))).ok());
    let Some(listen) = listen else {
        tracing::warn!("ROS_STATIC_PEERS: every localhost SPDP port of domain {domain} is taken: the static peers must contact catbench");
        return None;
    };
    let port = listen.local_addr().ok()?.port();
    let send = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).ok()?;
    listen.set_read_timeout(Some(Duration::from_millis(100))).ok()?;
    let to = destinations(domain, peers);
    let stop = Arc::new(AtomicBool::new(false));
    let thread_stop = stop.clone();
    let thread = std::thread::Builder::new().name("catbench-peers".into()).spawn(move || relay(&listen, &send, &prefix, &to, &thread_stop));
    match thread {
        Ok(t) => {
            tracing::info!(
                "ROS_STATIC_PEERS: announcing catbench to {} (relay on 127.0.0.1:{port})",
                peers.iter().map(IpAddr::to_string).collect::<Vec<_>>().join(", ")
            );
            Some(StaticPeerRelay { stop, thread: Some(t), port })
        }
        Err(e) => {
            tracing::warn!("ROS_STATIC_PEERS: cannot start the relay ({e}): the static peers must contact catbench");
            None
        }
    }
}

/// The relay's loop: each of the participant's own announcements to every destination.
fn relay(listen: &UdpSocket, send: &UdpSocket, prefix: &[u8], to: &[SocketAddr], stop: &AtomicBool) {
    let mut buf = vec![0u8; 65_536];
    let own = listen.local_addr().ok();
    while !stop.load(Ordering::Relaxed) {
        let Ok((n, _)) = listen.recv_from(&mut buf) else { continue };
        if !is_own_rtps(&buf[..n], prefix) {
            continue;
        }
        for dest in to.iter().filter(|d| Some(**d) != own) {
            if let Err(e) = send.send_to(&buf[..n], dest) {
                tracing::debug!("ROS_STATIC_PEERS: {dest}: {e}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peer_is_contacted_on_its_spdp_ports_a_loopback_one_above_rustdds_own() {
        assert_eq!((spdp_port(0, 0), spdp_port(1, 1), spdp_port(232, 0)), (7410, 7662, 65410));
        let remote: IpAddr = "10.0.0.5".parse().unwrap();
        let d = destinations(3, &[remote, IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        assert_eq!(d.len(), 32 + 20);
        assert_eq!((d[0], d[31]), (SocketAddr::new(remote, 8160), SocketAddr::new(remote, 8160 + 62)));
        assert_eq!(d[32], SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 8160 + 24));
    }

    #[test]
    fn only_the_participants_own_rtps_messages_are_sent_on() {
        let prefix = [7u8; 12];
        let mut msg = b"RTPS\x02\x04\x01\x0f".to_vec();
        msg.extend_from_slice(&prefix);
        msg.extend_from_slice(&[0; 8]);
        assert!(is_own_rtps(&msg, &prefix));
        assert!(!is_own_rtps(&msg, &[8u8; 12]), "another participant's");
        assert!(!is_own_rtps(&msg[..19], &prefix), "too short");
        msg[0] = b'X';
        assert!(!is_own_rtps(&msg, &prefix), "not RTPS");
    }
}
