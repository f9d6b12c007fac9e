//! The names ROS 2 gives things on DDS (as every RMW does, rmw_cyclonedds
//! and rmw_fastrtps alike): the topic `/cf1/pose` is the DDS topic
//! `rt/cf1/pose`, and the type `geometry_msgs/msg/PoseStamped` is the DDS
//! type `geometry_msgs::msg::dds_::PoseStamped_`.

/// The DDS topic of a ROS 2 topic: `rt` + the absolute name. A relative name
/// (`cf1/pose`) is taken as absolute, as a node in the root namespace would.
pub fn dds_topic(ros_topic: &str) -> String {
    format!("rt/{}", ros_topic.trim_start_matches('/'))
}

/// The ROS 2 topic of a DDS topic, if it is one (`rt/…`).
pub fn ros_topic(dds_topic: &str) -> Option<String> {
    dds_topic.strip_prefix("rt/").map(|t| format!("/{t}"))
}

/// The DDS type of a ROS 2 type: `pkg/msg/Type` → `pkg::msg::dds_::Type_`.
pub fn dds_type(ros_type: &str) -> String {
    match ros_type.rsplit_once('/') {
        Some((ns, name)) => format!("{}::dds_::{name}_", ns.replace('/', "::")),
        None => format!("{ros_type}_"),
    }
}

/// The ROS 2 type of a DDS type name: `pkg::msg::dds_::Type_` → `pkg/msg/Type`;
/// a name that does not follow the convention is returned as it is.
pub fn ros_type(dds_type: &str) -> String {
    match dds_type.split_once("::dds_::") {
        Some((ns, name)) => format!("{}/{}", ns.replace("::", "/"), name.strip_suffix('_').unwrap_or(name)),
        None => dds_type.to_string(),
    }
}

/// A topic name a ROS 2 graph accepts: non-empty, of letters, digits, `_`
/// and `/`, not ending in `/`, no `//`, no token starting with a digit.
pub fn check_topic(flag: &str, topic: &str) -> Result<(), String> {
    let name = topic.trim_start_matches('/');
    let tokens_ok = name.split('/').all(|t| !t.is_empty() && !t.starts_with(|c: char| c.is_ascii_digit()));
    let chars_ok = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/');
    if name.is_empty() || !tokens_ok || !chars_ok {
        return Err(format!("{flag} {topic:?}: not a ROS 2 topic name (letters, digits, `_`, tokens split by `/`)"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_names_map_to_the_dds_names_rmw_uses() {
        assert_eq!(dds_topic("/cf1/pose"), "rt/cf1/pose");
        assert_eq!(dds_topic("cf1/pose"), "rt/cf1/pose");
        assert_eq!(ros_topic("rt/catenary/lowest_point").as_deref(), Some("/catenary/lowest_point"));
        assert_eq!(ros_topic("DCPSParticipant"), None);
        assert_eq!(dds_type("geometry_msgs/msg/PoseStamped"), "geometry_msgs::msg::dds_::PoseStamped_");
        assert_eq!(dds_type("catenary_msgs/msg/CatenaryState"), "catenary_msgs::msg::dds_::CatenaryState_");
        assert_eq!(ros_type("geometry_msgs::msg::dds_::PointStamped_"), "geometry_msgs/msg/PointStamped");
        assert_eq!(ros_type("Weird"), "Weird");
    }

    #[test]
    fn bad_topic_names_are_refused_with_the_flag() {
        for good in ["/cf1/pose", "cf_a/pose", "/vrpn_client_node/cf1/pose"] {
            assert!(check_topic("--pose-a", good).is_ok(), "{good}");
        }
        for bad in ["", "/", "/cf1//pose", "/cf1/pose/", "/1cf/pose", "/cf 1/pose", "/cf-1"] {
            let e = check_topic("--pose-a", bad).unwrap_err();
            assert!(e.starts_with("--pose-a"), "{e}");
        }
    }
}
