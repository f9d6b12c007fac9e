//! Where the participant looks for the lab's graph: ROS 2's own settings,
//! as Jazzy defines them, so that catbench joins a lab exactly as its nodes
//! do.
//!
//! - `ROS_DOMAIN_ID` (or `--domain`): the DDS domain, 0–232.
//! - `ROS_AUTOMATIC_DISCOVERY_RANGE`: `SUBNET` (the default: every
//!   interface, multicast discovery), `LOCALHOST` (the loopback interface
//!   only, with unicast discovery to the local ports: no packet leaves the
//!   host), `OFF` (no automatic discovery: only the static peers), or
//!   `SYSTEM_DEFAULT` (as `SUBNET`).
//! - `ROS_STATIC_PEERS`: `;`-separated addresses always contacted, whatever
//!   the range (`crate::dds::static_peers`).

use std::net::{IpAddr, Ipv4Addr, ToSocketAddrs, UdpSocket};

/// The largest domain id whose ports fit the RTPS port mapping (7400 + 250 d).
pub const MAX_DOMAIN_ID: u16 = 232;

/// `ROS_AUTOMATIC_DISCOVERY_RANGE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Range {
    /// Every interface, multicast discovery.
    #[default]
    Subnet,
    /// The loopback interface only, unicast to the local ports.
    Localhost,
    /// No automatic discovery: the static peers only.
    Off,
}

/// Where to discover, on which domain.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Discovery {
    pub domain: u16,
    pub range: Range,
    /// `ROS_STATIC_PEERS`, resolved.
    pub static_peers: Vec<IpAddr>,
}

/// A setting that cannot be used: one line naming the variable or flag.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{name}={value:?}: {what}")]
pub struct DiscoveryError {
    pub name: &'static str,
    pub value: String,
    pub what: String,
}

impl Discovery {
    /// From the environment, with `--domain` (if given) over `ROS_DOMAIN_ID`.
    pub fn from_env(domain_flag: Option<u16>) -> Result<Discovery, DiscoveryError> {
        let var = |name: &str| std::env::var(name).ok().filter(|v| !v.trim().is_empty());
        Self::from_values(domain_flag, var("ROS_DOMAIN_ID"), var("ROS_AUTOMATIC_DISCOVERY_RANGE"), var("ROS_STATIC_PEERS"))
    }

    /// From the variables' values (`None`: unset or empty).
    pub fn from_values(domain_flag: Option<u16>, domain_id: Option<String>, range: Option<String>, peers: Option<String>) -> Result<Discovery, DiscoveryError> {
        let domain = match (domain_flag, domain_id) {
            (Some(d), _) => check_domain("--domain", d.to_string())?,
            (None, Some(v)) => check_domain("ROS_DOMAIN_ID", v)?,
            (None, None) => 0,
        };
        let range = match range.as_deref().map(str::trim) {
            None | Some("SUBNET") | Some("SYSTEM_DEFAULT") => Range::Subnet,
            Some("LOCALHOST") => Range::Localhost,
            Some("OFF") => Range::Off,
            Some(other) => {
                return Err(DiscoveryError {
                    name: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                    value: other.into(),
                    what: "expected SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT".into(),
                });
            }
        };
        let static_peers = peers.as_deref().map(parse_peers).transpose()?.unwrap_or_default();
        if range == Range::Off && static_peers.is_empty() {
            return Err(DiscoveryError {
                name: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                value: "OFF".into(),
                what: "with no ROS_STATIC_PEERS nothing can be discovered: set ROS_STATIC_PEERS or another range".into(),
            });
        }
        Ok(Discovery { domain, range, static_peers })
    }

    /// The interfaces the participant is pinned to (`None`: every interface):
    /// for `LOCALHOST` and `OFF` the loopback one, and the one the route to
    /// each remote static peer leaves by (so that the peer can answer).
    pub fn only_networks(&self) -> Option<Vec<IpAddr>> {
        if self.range == Range::Subnet {
            return None;
        }
        let mut networks = vec![IpAddr::V4(Ipv4Addr::LOCALHOST)];
        for local in self.static_peers.iter().filter(|p| !p.is_loopback()).filter_map(|p| local_address_towards(*p)) {
            if !networks.contains(&local) {
                networks.push(local);
            }
        }
        Some(networks)
    }

    /// One line for the log: domain, range, peers.
    pub fn describe(&self) -> String {
        let range = match self.range {
            Range::Subnet => "subnet (every interface, multicast)",
            Range::Localhost => "localhost (loopback only)",
            Range::Off => "off (static peers only)",
        };
        let peers: Vec<String> = self.static_peers.iter().map(IpAddr::to_string).collect();
        let peers = if peers.is_empty() { String::new() } else { format!(", static peers {}", peers.join(", ")) };
        format!("domain {}, discovery {range}{peers}", self.domain)
    }
}

/// The local address the route to `peer` leaves from. A UDP `connect`
/// sends nothing: it only chooses the route.
fn local_address_towards(peer: IpAddr) -> Option<IpAddr> {
    let socket = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).ok()?;
    socket.connect((peer, 7400)).ok()?;
    Some(socket.local_addr().ok()?.ip())
}

fn check_domain(name: &'static str, value: String) -> Result<u16, DiscoveryError> {
    match value.trim().parse::<u16>() {
        Ok(d) if d <= MAX_DOMAIN_ID => Ok(d),
        _ => Err(DiscoveryError { name, value, what: format!("a domain id is an integer from 0 to {MAX_DOMAIN_ID}") }),
    }
}

/// `ROS_STATIC_PEERS`: addresses or host names, separated by `;`.
fn parse_peers(text: &str) -> Result<Vec<IpAddr>, DiscoveryError> {
    let mut peers = Vec::new();
    for peer in text.split(';').map(str::trim).filter(|p| !p.is_empty()) {
        // Only a well-formed host name is looked up (no lookup of garbage).
        let host_name = peer.chars().all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '-');
        let resolve = || (peer, 0).to_socket_addrs().ok()?.map(|a| a.ip()).find(IpAddr::is_ipv4);
        let ip = peer.parse::<IpAddr>().ok().or_else(|| if host_name { resolve() } else { None });
        match ip {
            Some(ip) => peers.push(ip),
            None => {
                return Err(DiscoveryError {
                    name: "ROS_STATIC_PEERS",
                    value: text.into(),
                    what: format!("{peer:?} is neither an address nor a host name that resolves"),
                });
            }
        }
    }
    Ok(peers)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(domain: Option<u16>, id: Option<&str>, range: Option<&str>, peers: Option<&str>) -> Result<Discovery, DiscoveryError> {
        Discovery::from_values(domain, id.map(Into::into), range.map(Into::into), peers.map(Into::into))
    }

    #[test]
    fn the_flag_wins_over_ros_domain_id_and_the_default_is_domain_0_on_the_subnet() {
        assert_eq!(of(None, None, None, None).unwrap(), Discovery::default());
        assert_eq!(of(None, Some("7"), None, None).unwrap().domain, 7);
        assert_eq!(of(Some(3), Some("7"), None, None).unwrap().domain, 3);
        let e = of(None, Some("300"), None, None).unwrap_err().to_string();
        assert!(e.starts_with("ROS_DOMAIN_ID=\"300\"") && e.contains("232"), "{e}");
        assert!(of(Some(233), None, None, None).unwrap_err().to_string().starts_with("--domain"));
    }

    #[test]
    fn localhost_pins_the_participant_to_the_loopback_interface() {
        let d = of(None, None, Some("LOCALHOST"), None).unwrap();
        assert_eq!(d.range, Range::Localhost);
        assert_eq!(d.only_networks(), Some(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)]));
        assert_eq!(of(None, None, Some("SUBNET"), None).unwrap().only_networks(), None);
        assert_eq!(of(None, None, Some("SYSTEM_DEFAULT"), None).unwrap().range, Range::Subnet);
        let e = of(None, None, Some("lan"), None).unwrap_err().to_string();
        assert!(e.starts_with("ROS_AUTOMATIC_DISCOVERY_RANGE=\"lan\""), "{e}");
    }

    #[test]
    fn static_peers_parse_and_off_needs_them() {
        let d = of(None, None, Some("OFF"), Some("127.0.0.1; 127.0.0.2;")).unwrap();
        assert_eq!(d.static_peers, vec![IpAddr::V4(Ipv4Addr::new(127, 0, 0, 1)), IpAddr::V4(Ipv4Addr::new(127, 0, 0, 2))]);
        assert!(d.describe().contains("static peers 127.0.0.1, 127.0.0.2"), "{}", d.describe());
        assert!(of(None, None, Some("OFF"), None).unwrap_err().to_string().contains("ROS_STATIC_PEERS"));
        assert!(of(None, None, None, Some("not a host!")).unwrap_err().to_string().starts_with("ROS_STATIC_PEERS"));
    }
}
