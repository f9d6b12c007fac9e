//! Decoding ROS 1 serialized messages (little-endian, packed; strings and
//! variable arrays prefixed by a u32 length or count) by a plan compiled from
//! the parsed definition: each field of the definition, in its order, is
//! either taken into a field of one of our structs (found by name, its type
//! checked) or skipped by its size. Every length is checked against the
//! bytes left; compilation is bounded in depth and size.

use std::fmt;

use super::msgdef::{Arity, Builtin, Definition, Field, FieldType, MsgType};
use crate::msg::{Header, Point, PointStamped, Pose, PoseStamped, Quaternion, TfMessage, Transform, TransformStamped, Vector3};

/// What one of our structs needs of a field.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Want {
    F64,
    Str,
    Time,
    Msg(&'static [(&'static str, Want)]),
    List(&'static [(&'static str, Want)]),
}

impl Want {
    fn describe(self) -> &'static str {
        match self {
            Want::F64 => "float64",
            Want::Str => "string",
            Want::Time => "time",
            Want::Msg(_) => "a message",
            Want::List(_) => "a variable-length message array",
        }
    }
}

/// How to pass over a field that is not used.
#[derive(Debug)]
pub(crate) enum Skip {
    Fixed(usize),
    Str,
    /// `count` elements (`None`: a u32 count first), each at least `min` bytes.
    Seq {
        count: Option<u32>,
        elem: Box<Skip>,
        min: usize,
    },
    Msg(Vec<Skip>),
}

/// How to decode a wanted field: a builtin leaf, a message, or a list of messages.
#[derive(Debug)]
pub(crate) enum Plan {
    Leaf,
    Msg(Vec<Step>),
    List { elem: Box<Plan>, min: usize },
}

#[derive(Debug)]
pub(crate) enum Step {
    Skip(Skip),
    Take { slot: usize, name: String, plan: Plan },
}

/// Deepest nesting of types accepted (a recursive definition hits it).
const MAX_DEPTH: usize = 32;
/// Most plan nodes one definition may compile to.
const MAX_NODES: usize = 100_000;

struct Compiler<'d> {
    def: &'d Definition,
    nodes: usize,
}

/// Compile the plan for the definition's main type into `want`.
pub(crate) fn compile(def: &Definition, want: &'static [(&'static str, Want)]) -> Result<Plan, String> {
    let main = def.types.first().ok_or("empty definition")?;
    Compiler { def, nodes: 0 }.msg(main, want, "", 0)
}

impl<'d> Compiler<'d> {
    fn count(&mut self, depth: usize, name: &str) -> Result<(), String> {
        self.nodes += 1;
        if depth > MAX_DEPTH {
            return Err(format!("{name}: types nested deeper than {MAX_DEPTH} (a recursive definition?)"));
        }
        if self.nodes > MAX_NODES {
            return Err(format!("definition too large (over {MAX_NODES} fields when expanded)"));
        }
        Ok(())
    }

    fn lookup(&self, name: &str) -> Result<&'d MsgType, String> {
        let def: &'d Definition = self.def;
        def.get(name).ok_or_else(|| format!("type {name} is not defined"))
    }

    fn msg(&mut self, ty: &MsgType, want: &'static [(&'static str, Want)], path: &str, depth: usize) -> Result<Plan, String> {
        self.count(depth, &ty.name)?;
        if let Some((name, _)) = want.iter().find(|(n, _)| !ty.fields.iter().any(|f| f.name == *n)) {
            return Err(format!("{}: no field {path}{name}", ty.name));
        }
        let mut steps = Vec::new();
        for f in &ty.fields {
            match want.iter().position(|(n, _)| *n == f.name) {
                Some(slot) => {
                    let plan = self.field(ty, f, want[slot].1, &format!("{path}{}", f.name), depth)?;
                    steps.push(Step::Take { slot, name: f.name.clone(), plan });
                }
                None => match (self.skip(f, depth)?, steps.last_mut()) {
                    (Skip::Fixed(n), Some(Step::Skip(Skip::Fixed(m)))) => *m += n,
                    (s, _) => steps.push(Step::Skip(s)),
                },
            }
        }
        Ok(Plan::Msg(steps))
    }

    fn field(&mut self, ty: &MsgType, f: &Field, want: Want, path: &str, depth: usize) -> Result<Plan, String> {
        let sub = format!("{path}.");
        match (want, &f.ty, f.arity) {
            (Want::F64, FieldType::Builtin(Builtin::Float64), Arity::Scalar)
            | (Want::Str, FieldType::Builtin(Builtin::String), Arity::Scalar)
            | (Want::Time, FieldType::Builtin(Builtin::Time), Arity::Scalar) => Ok(Plan::Leaf),
            (Want::Msg(w), FieldType::Msg(name), Arity::Scalar) => {
                let t = self.lookup(name)?;
                self.msg(t, w, &sub, depth + 1)
            }
            (Want::List(w), FieldType::Msg(name), Arity::Var) => {
                let t = self.lookup(name)?;
                let elem = self.msg(t, w, &sub, depth + 1)?;
                let min = min_size(&self.skip_msg(t, depth + 1)?)?;
                Ok(Plan::List { elem: Box::new(elem), min })
            }
            _ => Err(format!("{}: field {path} has type {}, expected {}", ty.name, f.type_text(), want.describe())),
        }
    }

    fn skip(&mut self, f: &Field, depth: usize) -> Result<Skip, String> {
        self.count(depth, &f.name)?;
        let elem = match &f.ty {
            FieldType::Builtin(b) => b.size().map_or(Skip::Str, Skip::Fixed),
            FieldType::Msg(name) => {
                let t = self.lookup(name)?;
                self.skip_msg(t, depth + 1)?
            }
        };
        let too_big = || format!("field {} is too large", f.name);
        Ok(match (f.arity, elem) {
            (Arity::Scalar, e) => e,
            (Arity::Fixed(n), Skip::Fixed(k)) => Skip::Fixed(k.checked_mul(n as usize).ok_or_else(too_big)?),
            (Arity::Fixed(0), _) => Skip::Fixed(0),
            (Arity::Fixed(n), e) => Skip::Seq { count: Some(n), min: min_size(&e)?, elem: Box::new(e) },
            (Arity::Var, e) => Skip::Seq { count: None, min: min_size(&e)?, elem: Box::new(e) },
        })
    }

    fn skip_msg(&mut self, t: &MsgType, depth: usize) -> Result<Skip, String> {
        self.count(depth, &t.name)?;
        let parts = t.fields.iter().map(|f| self.skip(f, depth)).collect::<Result<Vec<_>, _>>()?;
        if parts.iter().all(|p| matches!(p, Skip::Fixed(_))) {
            let n = parts.iter().try_fold(0usize, |acc, p| match p {
                Skip::Fixed(k) => acc.checked_add(*k),
                _ => None,
            });
            return n.map(Skip::Fixed).ok_or_else(|| format!("{} is too large", t.name));
        }
        Ok(Skip::Msg(parts))
    }
}

/// The fewest bytes a value can take.
fn min_size(s: &Skip) -> Result<usize, String> {
    let too_big = || "a field is too large".to_string();
    match s {
        Skip::Fixed(n) => Ok(*n),
        Skip::Str | Skip::Seq { count: None, .. } => Ok(4),
        Skip::Seq { count: Some(n), min, .. } => min.checked_mul(*n as usize).ok_or_else(too_big),
        Skip::Msg(parts) => parts.iter().try_fold(0usize, |acc, p| acc.checked_add(min_size(p)?).ok_or_else(too_big)),
    }
}

/// A decoding failure and the field where it happened.
#[derive(Debug)]
pub(crate) struct DecodeError {
    path: String,
    what: String,
}

impl DecodeError {
    fn new(what: String) -> Self {
        DecodeError { path: String::new(), what }
    }

    fn within(mut self, name: &str) -> Self {
        self.path = match self.path.as_str() {
            "" => name.to_string(),
            p if p.starts_with('[') => format!("{name}{p}"),
            p => format!("{name}.{p}"),
        };
        self
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.path.as_str() {
            "" => write!(f, "{}", self.what),
            p => write!(f, "field {p}: {}", self.what),
        }
    }
}

type Dec<T> = Result<T, DecodeError>;

/// Reads a message's bytes, every length checked against what is left.
pub(crate) struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Cursor { b, pos: 0 }
    }

    pub fn remaining(&self) -> usize {
        self.b.len() - self.pos
    }

    fn take(&mut self, n: usize) -> Dec<&'a [u8]> {
        if n > self.remaining() {
            return Err(DecodeError::new(format!("needs {n} bytes at offset {}, {} remain", self.pos, self.remaining())));
        }
        self.pos += n;
        Ok(&self.b[self.pos - n..self.pos])
    }

    fn array<const N: usize>(&mut self) -> Dec<[u8; N]> {
        Ok(self.take(N)?.try_into().expect("take gives N bytes"))
    }

    fn u32(&mut self) -> Dec<u32> {
        self.array().map(u32::from_le_bytes)
    }

    fn f64(&mut self) -> Dec<f64> {
        self.array().map(f64::from_le_bytes)
    }

    fn string(&mut self) -> Dec<String> {
        let n = self.u32()? as usize;
        if n > self.remaining() {
            return Err(DecodeError::new(format!("string claims {n} bytes, {} remain", self.remaining())));
        }
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }

    /// ROS 1 time (u32 sec, u32 nsec) as ns since the epoch.
    fn time(&mut self) -> Dec<i64> {
        let (sec, nsec) = (self.u32()?, self.u32()?);
        if nsec >= 1_000_000_000 {
            return Err(DecodeError::new(format!("time nsec {nsec} ≥ 1e9")));
        }
        Ok(i64::from(sec) * 1_000_000_000 + i64::from(nsec))
    }

    /// A count of elements at least `min` bytes each, checked against what is left.
    fn count(&mut self, n: u32, min: usize) -> Dec<usize> {
        let n = n as usize;
        if min == 0 || n.checked_mul(min).is_none_or(|need| need > self.remaining()) {
            return Err(DecodeError::new(format!("array claims {n} elements of at least {min} bytes, {} remain", self.remaining())));
        }
        Ok(n)
    }

    fn skip(&mut self, s: &Skip) -> Dec<()> {
        match s {
            Skip::Fixed(n) => self.take(*n).map(drop),
            Skip::Str => {
                let n = self.u32()? as usize;
                self.take(n).map(drop)
            }
            Skip::Seq { count, elem, min } => {
                let n = match count {
                    Some(n) => *n,
                    None => self.u32()?,
                };
                if let Skip::Fixed(k) = **elem {
                    let bytes = (n as usize).checked_mul(k).ok_or_else(|| DecodeError::new(format!("array of {n} × {k} bytes")))?;
                    return self.take(bytes).map(drop);
                }
                for _ in 0..self.count(n, *min)? {
                    self.skip(elem)?;
                }
                Ok(())
            }
            Skip::Msg(parts) => parts.iter().try_for_each(|p| self.skip(p)),
        }
    }
}

/// One of our structs, filled field by field in the definition's order.
pub(crate) trait Target: Default {
    /// The fields it needs, by ROS name; `slot` below indexes this.
    const WANT: &'static [(&'static str, Want)];
    fn take(&mut self, slot: usize, plan: &Plan, c: &mut Cursor) -> Dec<()>;
}

pub(crate) fn decode_msg<T: Target>(plan: &Plan, c: &mut Cursor) -> Dec<T> {
    let Plan::Msg(steps) = plan else {
        return Err(DecodeError::new("plan is not a message's".into()));
    };
    let mut t = T::default();
    for step in steps {
        match step {
            Step::Skip(s) => c.skip(s)?,
            Step::Take { slot, name, plan } => t.take(*slot, plan, c).map_err(|e| e.within(name))?,
        }
    }
    Ok(t)
}

fn decode_list<T: Target>(plan: &Plan, c: &mut Cursor) -> Dec<Vec<T>> {
    let Plan::List { elem, min } = plan else {
        return Err(DecodeError::new("plan is not a list's".into()));
    };
    let n = c.u32()?;
    (0..c.count(n, *min)?).map(|i| decode_msg(elem, c).map_err(|e| e.within(&format!("[{i}]")))).collect()
}

macro_rules! xyz_target {
    ($t:ty) => {
        impl Target for $t {
            const WANT: &'static [(&'static str, Want)] = &[("x", Want::F64), ("y", Want::F64), ("z", Want::F64)];
            fn take(&mut self, slot: usize, _: &Plan, c: &mut Cursor) -> Dec<()> {
                let v = c.f64()?;
                *[&mut self.x, &mut self.y, &mut self.z][slot.min(2)] = v;
                Ok(())
            }
        }
    };
}
xyz_target!(Point);
xyz_target!(Vector3);

impl Target for Quaternion {
    const WANT: &'static [(&'static str, Want)] = &[("x", Want::F64), ("y", Want::F64), ("z", Want::F64), ("w", Want::F64)];
    fn take(&mut self, slot: usize, _: &Plan, c: &mut Cursor) -> Dec<()> {
        let v = c.f64()?;
        *[&mut self.x, &mut self.y, &mut self.z, &mut self.w][slot.min(3)] = v;
        Ok(())
    }
}

/// `std_msgs/Header`: `seq` is skipped (ROS 2 has none).
impl Target for Header {
    const WANT: &'static [(&'static str, Want)] = &[("stamp", Want::Time), ("frame_id", Want::Str)];
    fn take(&mut self, slot: usize, _: &Plan, c: &mut Cursor) -> Dec<()> {
        match slot {
            0 => self.stamp_ns = c.time()?,
            _ => self.frame_id = c.string()?,
        }
        Ok(())
    }
}

impl Target for Pose {
    const WANT: &'static [(&'static str, Want)] = &[("position", Want::Msg(Point::WANT)), ("orientation", Want::Msg(Quaternion::WANT))];
    fn take(&mut self, slot: usize, plan: &Plan, c: &mut Cursor) -> Dec<()> {
        match slot {
            0 => self.position = decode_msg(plan, c)?,
            _ => self.orientation = decode_msg(plan, c)?,
        }
        Ok(())
    }
}

impl Target for PoseStamped {
    const WANT: &'static [(&'static str, Want)] = &[("header", Want::Msg(Header::WANT)), ("pose", Want::Msg(Pose::WANT))];
    fn take(&mut self, slot: usize, plan: &Plan, c: &mut Cursor) -> Dec<()> {
        match slot {
            0 => self.header = decode_msg(plan, c)?,
            _ => self.pose = decode_msg(plan, c)?,
        }
        Ok(())
    }
}

impl Target for PointStamped {
    const WANT: &'static [(&'static str, Want)] = &[("header", Want::Msg(Header::WANT)), ("point", Want::Msg(Point::WANT))];
    fn take(&mut self, slot: usize, plan: &Plan, c: &mut Cursor) -> Dec<()> {
        match slot {
            0 => self.header = decode_msg(plan, c)?,
            _ => self.point = decode_msg(plan, c)?,
        }
        Ok(())
    }
}

impl Target for Transform {
    const WANT: &'static [(&'static str, Want)] = &[("translation", Want::Msg(Vector3::WANT)), ("rotation", Want::Msg(Quaternion::WANT))];
    fn take(&mut self, slot: usize, plan: &Plan, c: &mut Cursor) -> Dec<()> {
        match slot {
            0 => self.translation = decode_msg(plan, c)?,
            _ => self.rotation = decode_msg(plan, c)?,
        }
        Ok(())
    }
}

impl Target for TransformStamped {
    const WANT: &'static [(&'static str, Want)] =
        &[("header", Want::Msg(Header::WANT)), ("child_frame_id", Want::Str), ("transform", Want::Msg(Transform::WANT))];
    fn take(&mut self, slot: usize, plan: &Plan, c: &mut Cursor) -> Dec<()> {
        match slot {
            0 => self.header = decode_msg(plan, c)?,
            1 => self.child_frame_id = c.string()?,
            _ => self.transform = decode_msg(plan, c)?,
        }
        Ok(())
    }
}

impl Target for TfMessage {
    const WANT: &'static [(&'static str, Want)] = &[("transforms", Want::List(TransformStamped::WANT))];
    fn take(&mut self, _: usize, plan: &Plan, c: &mut Cursor) -> Dec<()> {
        self.transforms = decode_list(plan, c)?;
        Ok(())
    }
}
