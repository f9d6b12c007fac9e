//! ROS 1 messages, decoded from the connection's own `message_definition`
//! ([`msgdef`]) into this crate's [`Message`] types: `geometry_msgs/PoseStamped`,
//! `geometry_msgs/PointStamped`, `geometry_msgs/TransformStamped`, and
//! `tf2_msgs/TFMessage` or the older `tf/tfMessage`. The definition is parsed
//! once per connection into a plan; the fields our structs need are found in
//! it by name and type (`Header` is `std_msgs/Header`: `seq` is read and
//! dropped; `time` stamps become `stamp_ns`), every other field is skipped by
//! the size its definition gives. A definition without the expected fields is
//! refused with an error naming the field.

mod decode;
mod fast;
pub mod msgdef;

use decode::{Cursor, Plan, Target, compile, decode_msg};
use msgdef::Definition;

use crate::container::ChannelInfo;
use crate::error::{RecordError, Result};
use crate::flight::Message;
use crate::msg::{PointStamped, PoseStamped, TfMessage, TransformStamped};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Pose,
    Point,
    Transform,
    Tf,
}

/// Decodes the messages of one ROS 1 connection into [`Message`]s.
#[derive(Debug)]
pub struct Ros1Decoder {
    type_name: String,
    kind: Kind,
    plan: Plan,
    /// The definition lays a PoseStamped out as `std_msgs/Header` then
    /// `geometry_msgs/Pose` do (checked by the plan itself, see
    /// [`fast::is_standard_pose`]): it is read at its offsets.
    standard_pose: bool,
    /// Whether a standard pose keeps its frame id ([`Ros1Decoder::without_frame_ids`]).
    frame_ids: bool,
}

impl Ros1Decoder {
    /// A decoder for the ROS 1 type `type_name` (`pkg/Type`) as `definition`
    /// lays it out; `Ok(None)` for a type this crate does not use, an error
    /// for a definition that does not parse or lacks a field we need.
    pub fn new(type_name: &str, definition: &str) -> Result<Option<Ros1Decoder>> {
        let kind = match type_name {
            "geometry_msgs/PoseStamped" => Kind::Pose,
            "geometry_msgs/PointStamped" => Kind::Point,
            "geometry_msgs/TransformStamped" => Kind::Transform,
            "tf2_msgs/TFMessage" | "tf/tfMessage" => Kind::Tf,
            _ => return Ok(None),
        };
        let err = |what: String| RecordError::Ros1 { type_name: type_name.to_string(), what };
        let def = Definition::parse(type_name, definition).map_err(err)?;
        let want = match kind {
            Kind::Pose => PoseStamped::WANT,
            Kind::Point => PointStamped::WANT,
            Kind::Transform => TransformStamped::WANT,
            Kind::Tf => TfMessage::WANT,
        };
        let plan = compile(&def, want).map_err(err)?;
        let mut decoder = Ros1Decoder { type_name: type_name.to_string(), kind, plan, standard_pose: false, frame_ids: true };
        decoder.standard_pose = kind == Kind::Pose && fast::is_standard_pose(|d| decoder.decode_by_plan(d));
        Ok(Some(decoder))
    }

    /// The decoder for a channel of a ROS 1 bag (`message_encoding` `ros1`:
    /// the schema is the type and its definition); `Ok(None)` for another
    /// encoding or a type this crate does not use.
    pub fn for_channel(channel: &ChannelInfo) -> Result<Option<Ros1Decoder>> {
        if channel.message_encoding != "ros1" {
            return Ok(None);
        }
        Self::new(&channel.schema_name, &String::from_utf8_lossy(&channel.schema_data))
    }

    /// Leave a standard pose's frame id empty (any bytes are a ROS 1
    /// string, so nothing is lost but the copy): for a consumer that places
    /// poses by their topic, as the replay does ([`crate::FlightReader::without_frame_ids`]).
    pub fn without_frame_ids(mut self) -> Self {
        self.frame_ids = false;
        self
    }

    /// The ROS 1 type decoded.
    pub fn type_name(&self) -> &str {
        &self.type_name
    }

    /// Decode one serialized message; it must use every byte.
    pub fn decode(&self, data: &[u8]) -> Result<Message> {
        if self.standard_pose
            && let Some(p) = fast::pose_at_offsets(data, self.frame_ids)
        {
            return Ok(Message::Pose(p));
        }
        self.decode_by_plan(data)
    }

    /// [`Ros1Decoder::decode`] field by field, as the definition says.
    fn decode_by_plan(&self, data: &[u8]) -> Result<Message> {
        let mut c = Cursor::new(data);
        let decoded = match self.kind {
            Kind::Pose => decode_msg(&self.plan, &mut c).map(Message::Pose),
            Kind::Point => decode_msg(&self.plan, &mut c).map(Message::Point),
            Kind::Transform => decode_msg(&self.plan, &mut c).map(|m| Message::Transform(Box::new(m))),
            Kind::Tf => decode_msg(&self.plan, &mut c).map(Message::Tf),
        };
        let err = |what: String| RecordError::Ros1 { type_name: self.type_name.clone(), what };
        let message = decoded.map_err(|e| err(e.to_string()))?;
        match c.remaining() {
            0 => Ok(message),
            n => Err(err(format!("{n} bytes left after the message ({} bytes)", data.len()))),
        }
    }
}

/// The ROS 2 name of a ROS 1 type: `geometry_msgs/PoseStamped` →
/// `geometry_msgs/msg/PoseStamped`; `tf/tfMessage` → `tf2_msgs/msg/TFMessage`.
/// A name already in ROS 2 form, or without a package, is returned as is.
pub fn ros2_type_name(ros1: &str) -> String {
    match ros1 {
        "tf/tfMessage" => "tf2_msgs/msg/TFMessage".to_string(),
        n => match n.split_once('/') {
            Some((pkg, ty)) if !ty.contains('/') => format!("{pkg}/msg/{ty}"),
            _ => n.to_string(),
        },
    }
}

#[cfg(test)]
mod tests;
