//! The catbench flight-log format on MCAP: ROS 2 messages in CDR with embedded
//! `ros2msg` schemas, a non-blocking recorder, a streaming truncation-tolerant
//! reader, recovery of damaged logs, and importers for ROS 2 bags and Motive CSV.
