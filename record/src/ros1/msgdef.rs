//! ROS 1 message definitions (a connection's `message_definition`): the main
//! type's fields, then for each nested type a line of `=` and `MSG: pkg/Type`
//! followed by its fields. A field line is `TYPE NAME` with `TYPE` a builtin,
//! a message type (`pkg/Type`, or `Type` in the same package, or `Header` for
//! `std_msgs/Header`), optionally `[N]` or `[]`; `TYPE NAME=VALUE` is a
//! constant (not on the wire); `#` starts a comment.

/// A builtin field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    Bool,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64,
    String,
    Time,
    Duration,
}

impl Builtin {
    fn parse(s: &str) -> Option<Builtin> {
        Some(match s {
            "bool" => Builtin::Bool,
            "int8" | "byte" => Builtin::Int8,
            "uint8" | "char" => Builtin::UInt8,
            "int16" => Builtin::Int16,
            "uint16" => Builtin::UInt16,
            "int32" => Builtin::Int32,
            "uint32" => Builtin::UInt32,
            "int64" => Builtin::Int64,
            "uint64" => Builtin::UInt64,
            "float32" => Builtin::Float32,
            "float64" => Builtin::Float64,
            "string" => Builtin::String,
            "time" => Builtin::Time,
            "duration" => Builtin::Duration,
            _ => return None,
        })
    }

    /// Bytes on the wire; `None` for `string` (u32 length + bytes).
    pub fn size(self) -> Option<usize> {
        use Builtin::*;
        match self {
            Bool | Int8 | UInt8 => Some(1),
            Int16 | UInt16 => Some(2),
            Int32 | UInt32 | Float32 => Some(4),
            Int64 | UInt64 | Float64 | Time | Duration => Some(8),
            String => None,
        }
    }
}

/// A field's type: a builtin, or a message type by its full name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldType {
    Builtin(Builtin),
    Msg(String),
}

/// Scalar, fixed array `T[N]` or variable array `T[]` (u32 count first).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arity {
    Scalar,
    Fixed(u32),
    Var,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub ty: FieldType,
    pub arity: Arity,
}

impl Field {
    /// The type as written in a definition, resolved: `float64`, `std_msgs/Header[]`.
    pub fn type_text(&self) -> String {
        let base = match &self.ty {
            FieldType::Builtin(b) => format!("{b:?}").to_lowercase(),
            FieldType::Msg(m) => m.clone(),
        };
        match self.arity {
            Arity::Scalar => base,
            Arity::Fixed(n) => format!("{base}[{n}]"),
            Arity::Var => format!("{base}[]"),
        }
    }
}

/// One message type of a definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MsgType {
    pub name: String,
    pub fields: Vec<Field>,
}

/// A parsed definition: the main type first, then the nested ones; every
/// field's message type resolved to one of them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Definition {
    pub types: Vec<MsgType>,
}

impl Definition {
    /// Parse the definition of `type_name` (`pkg/Type`).
    pub fn parse(type_name: &str, text: &str) -> Result<Definition, String> {
        let mut types = vec![MsgType { name: type_name.to_string(), fields: Vec::new() }];
        let mut expect_name = false;
        for (n, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.len() >= 3 && line.bytes().all(|c| c == b'=') {
                expect_name = true;
                continue;
            }
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if expect_name {
                let name = line.strip_prefix("MSG:").ok_or_else(|| format!("line {}: expected MSG: pkg/Type after a separator, found {line:?}", n + 1))?;
                types.push(MsgType { name: name.trim().to_string(), fields: Vec::new() });
                expect_name = false;
                continue;
            }
            if let Some(field) = parse_line(line).map_err(|e| format!("line {}: {e}", n + 1))? {
                let current = types.last_mut().expect("the main type is first");
                if current.fields.iter().any(|f| f.name == field.name) {
                    return Err(format!("line {}: field {} of {} defined twice", n + 1, field.name, current.name));
                }
                current.fields.push(field);
            }
        }
        let mut def = Definition { types };
        def.resolve()?;
        Ok(def)
    }

    /// The type named `name`.
    pub fn get(&self, name: &str) -> Option<&MsgType> {
        self.types.iter().find(|t| t.name == name)
    }

    /// Give every message-typed field the full name of a type present.
    fn resolve(&mut self) -> Result<(), String> {
        let names: Vec<String> = self.types.iter().map(|t| t.name.clone()).collect();
        for t in &mut self.types {
            let package = t.name.split_once('/').map_or("", |(p, _)| p);
            for f in &mut t.fields {
                let FieldType::Msg(written) = &f.ty else {
                    continue;
                };
                let full =
                    resolve_name(written, package, &names).ok_or_else(|| format!("field {} of {}: type {written} has no MSG: section", f.name, t.name))?;
                f.ty = FieldType::Msg(full);
            }
        }
        Ok(())
    }
}

/// `Header` is `std_msgs/Header`; `Type` is `pkg/Type` of the containing
/// package, or else the only type of that short name.
fn resolve_name(written: &str, package: &str, names: &[String]) -> Option<String> {
    let candidate = match written {
        "Header" => "std_msgs/Header".to_string(),
        w if w.contains('/') => w.to_string(),
        w => format!("{package}/{w}"),
    };
    if names.contains(&candidate) {
        return Some(candidate);
    }
    let short = candidate.rsplit('/').next().unwrap_or_default();
    let mut same = names.iter().filter(|n| n.rsplit('/').next() == Some(short));
    match (same.next(), same.next()) {
        (Some(only), None) => Some(only.clone()),
        _ => None,
    }
}

fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic()) && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

/// A field, or `None` for a constant.
fn parse_line(line: &str) -> Result<Option<Field>, String> {
    let eq = line.find('=');
    let hash = line.find('#');
    let is_constant = matches!((eq, hash), (Some(e), None) if e > 0) || matches!((eq, hash), (Some(e), Some(h)) if e < h);
    let code = match hash {
        Some(h) if !is_constant => &line[..h],
        _ => line,
    };
    let mut words = code.split_whitespace();
    let ty = words.next().ok_or("empty field")?;
    if is_constant {
        return Builtin::parse(ty).map(|_| None).ok_or_else(|| format!("constant of non-builtin type {ty:?}"));
    }
    let name = words.next().ok_or_else(|| format!("field of type {ty} has no name"))?;
    if words.next().is_some() || !is_ident(name) {
        return Err(format!("bad field line {line:?}"));
    }
    let (base, arity) = parse_array(ty)?;
    let ty = match Builtin::parse(base) {
        Some(b) => FieldType::Builtin(b),
        None if base.split('/').all(is_ident) && base.split('/').count() <= 2 => FieldType::Msg(base.to_string()),
        None => return Err(format!("bad type {base:?}")),
    };
    Ok(Some(Field { name: name.to_string(), ty, arity }))
}

fn parse_array(ty: &str) -> Result<(&str, Arity), String> {
    let Some(open) = ty.find('[') else {
        return Ok((ty, Arity::Scalar));
    };
    let inner = ty[open + 1..].strip_suffix(']').ok_or_else(|| format!("bad array type {ty:?}"))?;
    if inner.is_empty() {
        return Ok((&ty[..open], Arity::Var));
    }
    let n = inner.parse::<u32>().map_err(|_| format!("bad array length in {ty:?}"))?;
    Ok((&ty[..open], Arity::Fixed(n)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const POSE_STAMPED: &str = "# A Pose with reference coordinate frame and timestamp\nHeader header\nPose pose\n\n\
        ================================================================================\nMSG: std_msgs/Header\n\
        # sequence ID: consecutively increasing ID \nuint32 seq\n#Two-integer timestamp\ntime stamp\nstring frame_id\n\n\
        ================================================================================\nMSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n\n\
        ================================================================================\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\n\
        ================================================================================\nMSG: geometry_msgs/Quaternion\n\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";

    fn f(name: &str, ty: FieldType, arity: Arity) -> Field {
        Field { name: name.into(), ty, arity }
    }

    #[test]
    fn the_genuine_pose_stamped_definition_parses_with_resolved_types() {
        let d = Definition::parse("geometry_msgs/PoseStamped", POSE_STAMPED).unwrap();
        let names: Vec<&str> = d.types.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["geometry_msgs/PoseStamped", "std_msgs/Header", "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion"]);
        assert_eq!(
            d.types[0].fields,
            [f("header", FieldType::Msg("std_msgs/Header".into()), Arity::Scalar), f("pose", FieldType::Msg("geometry_msgs/Pose".into()), Arity::Scalar)]
        );
        let header = d.get("std_msgs/Header").unwrap();
        assert_eq!(header.fields[0], f("seq", FieldType::Builtin(Builtin::UInt32), Arity::Scalar));
        assert_eq!(header.fields[1].ty, FieldType::Builtin(Builtin::Time));
        assert_eq!(d.get("geometry_msgs/Pose").unwrap().fields[1].ty, FieldType::Msg("geometry_msgs/Quaternion".into()));
        assert_eq!(d.get("geometry_msgs/Quaternion").unwrap().fields.len(), 4);
    }

    #[test]
    fn constants_comments_and_arrays() {
        let text = "int32 A=1 # a constant\nstring S=has # inside = too\nuint8 FLAG = 3\nfloat64[9] covariance # row-major, x=1\nstring[] names\nchar c\nbyte b\ntime t";
        let d = Definition::parse("p/T", text).unwrap();
        let fields = &d.types[0].fields;
        assert_eq!(fields.len(), 5, "{fields:?}");
        assert_eq!(fields[0], f("covariance", FieldType::Builtin(Builtin::Float64), Arity::Fixed(9)));
        assert_eq!(fields[1], f("names", FieldType::Builtin(Builtin::String), Arity::Var));
        assert_eq!(fields[2].ty, FieldType::Builtin(Builtin::UInt8));
        assert_eq!(fields[3].ty, FieldType::Builtin(Builtin::Int8));
        assert_eq!(fields[0].type_text(), "float64[9]");
    }

    #[test]
    fn bad_definitions_are_refused_naming_the_line_or_field() {
        for (text, needle) in [
            ("float64 x\nfloat64 x", "defined twice"),
            ("Foo thing", "type Foo has no MSG: section"),
            ("float64[x] v", "bad array length"),
            ("float64", "has no name"),
            ("float64 x y", "bad field line"),
            ("float64 x\n=====\nnot a msg line\nint8 y", "expected MSG:"),
            ("Foo A=1", "constant of non-builtin"),
            ("float64[3 v", "bad array type"),
            ("a/b/c x", "bad type"),
        ] {
            let e = Definition::parse("p/T", text).unwrap_err();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn an_unqualified_type_resolves_to_the_only_one_of_that_name() {
        let text = "Thing t\n===\nMSG: other_pkg/Thing\nint8 a";
        let d = Definition::parse("p/T", text).unwrap();
        assert_eq!(d.types[0].fields[0].ty, FieldType::Msg("other_pkg/Thing".into()));
    }
}
