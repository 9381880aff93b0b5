//! The pure TraCI codec: encodes into a `Vec<u8>`, decodes from a `&[u8]`. No I/O.
//!
//! Decoding never panics: short input is [`WireError::Incomplete`], anything else that is wrong
//! is another [`WireError`]. Lengths are bounded by [`MAX_MESSAGE_LEN`], [`MAX_STRING_LEN`] and
//! [`MAX_DEPTH`], so hostile lengths cannot trigger huge allocations. Encoders write a body
//! first and its length afterwards ([`write_command`], [`begin_message`]/[`finish_message`]).

use super::constants::{ResultCode, TypeTag};
use super::error::WireError;

/// Largest message this client sends or accepts (SUMO's replies for big nets stay far below).
pub const MAX_MESSAGE_LEN: usize = 64 << 20;
/// Largest string (or string list) accepted, in bytes.
pub const MAX_STRING_LEN: usize = 16 << 20;
/// Deepest compound nesting accepted.
pub const MAX_DEPTH: usize = 16;

// ---------------------------------------------------------------------------------------------
// Value types
// ---------------------------------------------------------------------------------------------

/// A 2D position (tag 0x01), metres in SUMO's network coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Position2D {
    pub x: f64,
    pub y: f64,
}

/// A 3D position (tag 0x03).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Position3D {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// A geographic position (tag 0x00).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LonLat {
    pub lon: f64,
    pub lat: f64,
}

/// A geographic position with altitude (tag 0x02).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LonLatAlt {
    pub lon: f64,
    pub lat: f64,
    pub alt: f64,
}

/// A position on the road network (tag 0x04).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RoadMapPosition {
    pub edge_id: String,
    pub pos: f64,
    pub lane_index: u8,
}

/// An RGBA colour (tag 0x11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Color {
    pub r: u8,
    pub g: u8,
    pub b: u8,
    pub a: u8,
}

impl Color {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Color {
        Color { r, g, b, a: 255 }
    }
}

/// A polygon or shape (tag 0x06).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polygon(pub Vec<Position2D>);

/// Any typed TraCI value; compounds nest. Used for generic decoding and by the fuzz target.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    LonLat(LonLat),
    Position2D(Position2D),
    LonLatAlt(LonLatAlt),
    Position3D(Position3D),
    RoadMapPosition(RoadMapPosition),
    Polygon(Polygon),
    UByte(u8),
    Byte(i8),
    Int(i32),
    Double(f64),
    String(String),
    StringList(Vec<String>),
    Compound(Vec<Value>),
    DoubleList(Vec<f64>),
    Color(Color),
}

impl Value {
    /// The value's type tag.
    pub fn tag(&self) -> TypeTag {
        match self {
            Value::LonLat(_) => TypeTag::LonLat,
            Value::Position2D(_) => TypeTag::Position2D,
            Value::LonLatAlt(_) => TypeTag::LonLatAlt,
            Value::Position3D(_) => TypeTag::Position3D,
            Value::RoadMapPosition(_) => TypeTag::RoadMapPosition,
            Value::Polygon(_) => TypeTag::Polygon,
            Value::UByte(_) => TypeTag::UByte,
            Value::Byte(_) => TypeTag::Byte,
            Value::Int(_) => TypeTag::Int,
            Value::Double(_) => TypeTag::Double,
            Value::String(_) => TypeTag::String,
            Value::StringList(_) => TypeTag::StringList,
            Value::Compound(_) => TypeTag::Compound,
            Value::DoubleList(_) => TypeTag::DoubleList,
            Value::Color(_) => TypeTag::Color,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Reader
// ---------------------------------------------------------------------------------------------

/// A cursor over TraCI bytes. Every read checks the remaining length first.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Reader { buf, pos: 0 }
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    /// True when everything was read.
    pub fn is_empty(&self) -> bool {
        self.remaining() == 0
    }
    /// Offset of the cursor from the start of the buffer.
    pub fn position(&self) -> usize {
        self.pos
    }
    /// The unread bytes.
    pub fn rest(&self) -> &'a [u8] {
        &self.buf[self.pos..]
    }
    /// Fails unless everything was read.
    pub fn finish(&self, what: &'static str) -> Result<(), WireError> {
        match self.remaining() {
            0 => Ok(()),
            count => Err(WireError::TrailingBytes { what, count }),
        }
    }

    /// Takes the next `n` bytes.
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], WireError> {
        let rem = self.remaining();
        if n > rem {
            return Err(WireError::Incomplete { needed: n - rem });
        }
        let out = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], WireError> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.bytes(N)?);
        Ok(out)
    }
    /// Raw unsigned byte.
    pub fn u8(&mut self) -> Result<u8, WireError> {
        Ok(self.array::<1>()?[0])
    }
    /// Raw signed byte.
    pub fn i8(&mut self) -> Result<i8, WireError> {
        Ok(self.u8()? as i8)
    }
    /// Raw big-endian i32.
    pub fn i32(&mut self) -> Result<i32, WireError> {
        Ok(i32::from_be_bytes(self.array()?))
    }
    /// Raw big-endian u32.
    pub fn u32(&mut self) -> Result<u32, WireError> {
        Ok(u32::from_be_bytes(self.array()?))
    }
    /// Raw big-endian f64.
    pub fn f64(&mut self) -> Result<f64, WireError> {
        Ok(f64::from_be_bytes(self.array()?))
    }
    /// A non-negative count or length bounded by `limit`.
    fn length(&mut self, what: &'static str, limit: usize) -> Result<usize, WireError> {
        let n = self.i32()?;
        if n < 0 {
            return Err(WireError::InvalidLength {
                what,
                len: n.into(),
            });
        }
        let n = n as usize;
        if n > limit {
            return Err(WireError::TooLong {
                what,
                len: n,
                limit,
            });
        }
        Ok(n)
    }
    /// Raw string (i32 length + bytes), borrowed from the buffer.
    pub fn str(&mut self) -> Result<&'a str, WireError> {
        let n = self.length("string", MAX_STRING_LEN)?;
        std::str::from_utf8(self.bytes(n)?).map_err(|_| WireError::InvalidUtf8)
    }
    /// Raw string list (i32 count + raw strings), appended to `out` (reuse it to avoid allocs).
    pub fn string_list_into(&mut self, out: &mut Vec<String>) -> Result<(), WireError> {
        let n = self.length("string list", MAX_STRING_LEN)?;
        // Each string needs at least its 4-byte length: a count beyond that is truncated data.
        if n.saturating_mul(4) > self.remaining() {
            return Err(WireError::Incomplete {
                needed: n * 4 - self.remaining(),
            });
        }
        for _ in 0..n {
            out.push(self.str()?.to_owned());
        }
        Ok(())
    }
    /// The next type tag.
    pub fn tag(&mut self) -> Result<TypeTag, WireError> {
        TypeTag::try_from(self.u8()?)
    }
    /// Reads a type tag and checks it.
    pub fn expect_tag(&mut self, expected: TypeTag) -> Result<(), WireError> {
        let got = self.tag()?;
        if got != expected {
            return Err(WireError::UnexpectedType { expected, got });
        }
        Ok(())
    }
    /// Typed double.
    pub fn typed_f64(&mut self) -> Result<f64, WireError> {
        self.expect_tag(TypeTag::Double)?;
        self.f64()
    }
    /// Typed integer.
    pub fn typed_i32(&mut self) -> Result<i32, WireError> {
        self.expect_tag(TypeTag::Int)?;
        self.i32()
    }
    /// Typed string, borrowed.
    pub fn typed_str(&mut self) -> Result<&'a str, WireError> {
        self.expect_tag(TypeTag::String)?;
        self.str()
    }
    /// Typed compound header: returns the item count.
    pub fn compound(&mut self) -> Result<usize, WireError> {
        self.expect_tag(TypeTag::Compound)?;
        self.length("compound", MAX_MESSAGE_LEN)
    }

    /// Next command (`len id payload`, or the extended `0 i32len id payload`).
    pub fn command(&mut self) -> Result<RawCommand<'a>, WireError> {
        let short = self.u8()?;
        let (header, total) = if short == 0 {
            let len = self.i32()?;
            if len < 6 {
                return Err(WireError::InvalidLength {
                    what: "extended command",
                    len: len.into(),
                });
            }
            (6usize, len as usize)
        } else {
            if short < 2 {
                return Err(WireError::InvalidLength {
                    what: "command",
                    len: short.into(),
                });
            }
            (2usize, short as usize)
        };
        let id = self.u8()?;
        let payload = self.bytes(total - header)?;
        Ok(RawCommand { id, payload })
    }
    /// The id of the next command without consuming it (None if there is no complete header).
    pub fn peek_command_id(&self) -> Option<u8> {
        let mut probe = self.clone();
        if probe.u8().ok()? == 0 {
            probe.i32().ok()?;
        }
        probe.u8().ok()
    }

    /// Any typed value, nested compounds bounded by [`MAX_DEPTH`].
    pub fn value(&mut self) -> Result<Value, WireError> {
        self.value_at(0)
    }
    fn value_at(&mut self, depth: usize) -> Result<Value, WireError> {
        let tag = self.tag()?;
        self.untagged_value(tag, depth)
    }
    fn untagged_value(&mut self, tag: TypeTag, depth: usize) -> Result<Value, WireError> {
        Ok(match tag {
            TypeTag::LonLat => Value::LonLat(LonLat {
                lon: self.f64()?,
                lat: self.f64()?,
            }),
            TypeTag::Position2D => Value::Position2D(self.position2d()?),
            TypeTag::LonLatAlt => Value::LonLatAlt(LonLatAlt {
                lon: self.f64()?,
                lat: self.f64()?,
                alt: self.f64()?,
            }),
            TypeTag::Position3D => Value::Position3D(Position3D {
                x: self.f64()?,
                y: self.f64()?,
                z: self.f64()?,
            }),
            TypeTag::RoadMapPosition => Value::RoadMapPosition(RoadMapPosition {
                edge_id: self.str()?.to_owned(),
                pos: self.f64()?,
                lane_index: self.u8()?,
            }),
            TypeTag::Polygon => Value::Polygon(self.polygon()?),
            TypeTag::UByte => Value::UByte(self.u8()?),
            TypeTag::Byte => Value::Byte(self.i8()?),
            TypeTag::Int => Value::Int(self.i32()?),
            TypeTag::Double => Value::Double(self.f64()?),
            TypeTag::String => Value::String(self.str()?.to_owned()),
            TypeTag::StringList => {
                let mut v = Vec::new();
                self.string_list_into(&mut v)?;
                Value::StringList(v)
            }
            TypeTag::Compound => {
                if depth >= MAX_DEPTH {
                    return Err(WireError::TooDeep { limit: MAX_DEPTH });
                }
                let n = self.length("compound", MAX_MESSAGE_LEN)?;
                // Every item has at least a tag byte.
                if n > self.remaining() {
                    return Err(WireError::Incomplete {
                        needed: n - self.remaining(),
                    });
                }
                let mut items = Vec::with_capacity(n);
                for _ in 0..n {
                    items.push(self.value_at(depth + 1)?);
                }
                Value::Compound(items)
            }
            TypeTag::DoubleList => {
                let n = self.length("double list", MAX_MESSAGE_LEN / 8)?;
                if n * 8 > self.remaining() {
                    return Err(WireError::Incomplete {
                        needed: n * 8 - self.remaining(),
                    });
                }
                Value::DoubleList((0..n).map(|_| self.f64()).collect::<Result<_, _>>()?)
            }
            TypeTag::Color => Value::Color(self.color()?),
        })
    }
    fn position2d(&mut self) -> Result<Position2D, WireError> {
        Ok(Position2D {
            x: self.f64()?,
            y: self.f64()?,
        })
    }
    fn color(&mut self) -> Result<Color, WireError> {
        let [r, g, b, a] = self.array()?;
        Ok(Color { r, g, b, a })
    }
    fn polygon(&mut self) -> Result<Polygon, WireError> {
        let short = self.u8()?;
        let n = if short == 0 {
            self.length("polygon", MAX_MESSAGE_LEN / 16)?
        } else {
            short as usize
        };
        if n * 16 > self.remaining() {
            return Err(WireError::Incomplete {
                needed: n * 16 - self.remaining(),
            });
        }
        Ok(Polygon(
            (0..n)
                .map(|_| self.position2d())
                .collect::<Result<_, _>>()?,
        ))
    }

    /// Skips one typed value without building it (used to index subscription blocks).
    pub fn skip_value(&mut self) -> Result<(), WireError> {
        self.skip_value_at(0)
    }
    fn skip_value_at(&mut self, depth: usize) -> Result<(), WireError> {
        match self.tag()? {
            TypeTag::LonLat | TypeTag::Position2D => self.bytes(16).map(drop),
            TypeTag::LonLatAlt | TypeTag::Position3D => self.bytes(24).map(drop),
            TypeTag::RoadMapPosition => {
                self.str()?;
                self.bytes(9).map(drop)
            }
            TypeTag::Polygon => self.polygon().map(drop),
            TypeTag::UByte | TypeTag::Byte => self.bytes(1).map(drop),
            TypeTag::Int | TypeTag::Color => self.bytes(4).map(drop),
            TypeTag::Double => self.bytes(8).map(drop),
            TypeTag::String => self.str().map(drop),
            TypeTag::StringList => {
                let n = self.length("string list", MAX_STRING_LEN)?;
                for _ in 0..n {
                    self.str()?;
                }
                Ok(())
            }
            TypeTag::Compound => {
                if depth >= MAX_DEPTH {
                    return Err(WireError::TooDeep { limit: MAX_DEPTH });
                }
                let n = self.length("compound", MAX_MESSAGE_LEN)?;
                for _ in 0..n {
                    self.skip_value_at(depth + 1)?;
                }
                Ok(())
            }
            TypeTag::DoubleList => {
                let n = self.length("double list", MAX_MESSAGE_LEN / 8)?;
                self.bytes(n * 8).map(drop)
            }
        }
    }
}

/// One framed command: its id and its payload (after the length and id).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawCommand<'a> {
    pub id: u8,
    pub payload: &'a [u8],
}

/// A status response: `result` plus SUMO's description (empty when OK).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status<'a> {
    pub command: u8,
    pub result: ResultCode,
    pub description: &'a str,
}

impl<'a> Status<'a> {
    /// Decodes a status response command.
    pub fn decode(cmd: RawCommand<'a>) -> Result<Status<'a>, WireError> {
        let mut r = Reader::new(cmd.payload);
        let result = ResultCode::try_from(r.u8()?)?;
        let description = r.str()?;
        r.finish("status response")?;
        Ok(Status {
            command: cmd.id,
            result,
            description,
        })
    }
}

/// Splits the first complete message off `buf`: returns its body (after the 4-byte length)
/// and the total number of bytes it occupies.
pub fn split_message(buf: &[u8]) -> Result<(&[u8], usize), WireError> {
    let mut r = Reader::new(buf);
    let total = r.u32()? as usize;
    if total < 4 {
        return Err(WireError::InvalidLength {
            what: "message",
            len: total as i64,
        });
    }
    if total > MAX_MESSAGE_LEN {
        return Err(WireError::TooLong {
            what: "message",
            len: total,
            limit: MAX_MESSAGE_LEN,
        });
    }
    let body = r.bytes(total - 4)?;
    Ok((body, total))
}

// ---------------------------------------------------------------------------------------------
// Writer
// ---------------------------------------------------------------------------------------------

/// Raw and typed TraCI writes onto a byte buffer.
pub trait WireWrite {
    fn put_u8(&mut self, v: u8);
    fn put_i8(&mut self, v: i8);
    fn put_i32(&mut self, v: i32);
    fn put_f64(&mut self, v: f64);
    /// Raw string. Lengths above `i32::MAX` cannot be sent; [`finish_message`] rejects them
    /// as too long anyway, so they are clamped here rather than panicking.
    fn put_str(&mut self, v: &str);
    fn put_string_list<S: AsRef<str>>(&mut self, items: &[S]);
    fn put_tag(&mut self, tag: TypeTag);
    fn put_typed_u8(&mut self, v: u8);
    fn put_typed_i8(&mut self, v: i8);
    fn put_typed_i32(&mut self, v: i32);
    fn put_typed_f64(&mut self, v: f64);
    fn put_typed_str(&mut self, v: &str);
    fn put_typed_string_list<S: AsRef<str>>(&mut self, items: &[S]);
    fn put_typed_color(&mut self, c: Color);
    /// Compound header; the caller then writes `items` typed values.
    fn put_compound(&mut self, items: usize);
    fn put_value(&mut self, v: &Value);
}

fn clamp_len(n: usize) -> i32 {
    i32::try_from(n).unwrap_or(i32::MAX)
}

impl WireWrite for Vec<u8> {
    fn put_u8(&mut self, v: u8) {
        self.push(v);
    }
    fn put_i8(&mut self, v: i8) {
        self.push(v as u8);
    }
    fn put_i32(&mut self, v: i32) {
        self.extend_from_slice(&v.to_be_bytes());
    }
    fn put_f64(&mut self, v: f64) {
        self.extend_from_slice(&v.to_be_bytes());
    }
    fn put_str(&mut self, v: &str) {
        self.put_i32(clamp_len(v.len()));
        self.extend_from_slice(v.as_bytes());
    }
    fn put_string_list<S: AsRef<str>>(&mut self, items: &[S]) {
        self.put_i32(clamp_len(items.len()));
        for s in items {
            self.put_str(s.as_ref());
        }
    }
    fn put_tag(&mut self, tag: TypeTag) {
        self.push(tag as u8);
    }
    fn put_typed_u8(&mut self, v: u8) {
        self.put_tag(TypeTag::UByte);
        self.push(v);
    }
    fn put_typed_i8(&mut self, v: i8) {
        self.put_tag(TypeTag::Byte);
        self.put_i8(v);
    }
    fn put_typed_i32(&mut self, v: i32) {
        self.put_tag(TypeTag::Int);
        self.put_i32(v);
    }
    fn put_typed_f64(&mut self, v: f64) {
        self.put_tag(TypeTag::Double);
        self.put_f64(v);
    }
    fn put_typed_str(&mut self, v: &str) {
        self.put_tag(TypeTag::String);
        self.put_str(v);
    }
    fn put_typed_string_list<S: AsRef<str>>(&mut self, items: &[S]) {
        self.put_tag(TypeTag::StringList);
        self.put_string_list(items);
    }
    fn put_typed_color(&mut self, c: Color) {
        self.put_tag(TypeTag::Color);
        self.extend_from_slice(&[c.r, c.g, c.b, c.a]);
    }
    fn put_compound(&mut self, items: usize) {
        self.put_tag(TypeTag::Compound);
        self.put_i32(clamp_len(items));
    }
    fn put_value(&mut self, v: &Value) {
        self.put_tag(v.tag());
        match v {
            Value::LonLat(p) => {
                self.put_f64(p.lon);
                self.put_f64(p.lat);
            }
            Value::Position2D(p) => {
                self.put_f64(p.x);
                self.put_f64(p.y);
            }
            Value::LonLatAlt(p) => {
                self.put_f64(p.lon);
                self.put_f64(p.lat);
                self.put_f64(p.alt);
            }
            Value::Position3D(p) => {
                self.put_f64(p.x);
                self.put_f64(p.y);
                self.put_f64(p.z);
            }
            Value::RoadMapPosition(p) => {
                self.put_str(&p.edge_id);
                self.put_f64(p.pos);
                self.put_u8(p.lane_index);
            }
            Value::Polygon(p) => {
                // Short count when it fits in a byte (and is not 0, which flags the long form).
                match u8::try_from(p.0.len()) {
                    Ok(n) if n > 0 => self.put_u8(n),
                    _ => {
                        self.put_u8(0);
                        self.put_i32(clamp_len(p.0.len()));
                    }
                }
                for q in &p.0 {
                    self.put_f64(q.x);
                    self.put_f64(q.y);
                }
            }
            Value::UByte(x) => self.put_u8(*x),
            Value::Byte(x) => self.put_i8(*x),
            Value::Int(x) => self.put_i32(*x),
            Value::Double(x) => self.put_f64(*x),
            Value::String(s) => self.put_str(s),
            Value::StringList(l) => self.put_string_list(l),
            Value::Compound(items) => {
                self.put_i32(clamp_len(items.len()));
                for item in items {
                    self.put_value(item);
                }
            }
            Value::DoubleList(l) => {
                self.put_i32(clamp_len(l.len()));
                for x in l {
                    self.put_f64(*x);
                }
            }
            Value::Color(c) => self.extend_from_slice(&[c.r, c.g, c.b, c.a]),
        }
    }
}

/// Appends one command: `body` writes the payload, then the length is filled in. Short
/// commands get the 1-byte length, longer ones the extended form.
pub fn write_command(buf: &mut Vec<u8>, id: u8, body: impl FnOnce(&mut Vec<u8>)) {
    let start = buf.len();
    // Reserve the extended header (0, i32 len, id); shrink it afterwards if the command is short.
    buf.extend_from_slice(&[0, 0, 0, 0, 0, id]);
    body(buf);
    let payload = buf.len() - start - 6;
    if payload + 2 <= u8::MAX as usize {
        buf[start] = (payload + 2) as u8;
        buf[start + 1] = id;
        buf.copy_within(start + 6.., start + 2);
        buf.truncate(buf.len() - 4);
    } else {
        let len = clamp_len(payload + 6);
        buf[start + 1..start + 5].copy_from_slice(&len.to_be_bytes());
    }
}

/// Starts a message in `buf` (a 4-byte length placeholder); returns its start offset.
pub fn begin_message(buf: &mut Vec<u8>) -> usize {
    let start = buf.len();
    buf.extend_from_slice(&[0; 4]);
    start
}

/// Fills in the length of the message begun at `start`.
pub fn finish_message(buf: &mut [u8], start: usize) -> Result<(), WireError> {
    let total = buf.len() - start;
    if total > MAX_MESSAGE_LEN {
        return Err(WireError::TooLong {
            what: "message",
            len: total,
            limit: MAX_MESSAGE_LEN,
        });
    }
    buf[start..start + 4].copy_from_slice(&(total as u32).to_be_bytes());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Typed decoding of variable values
// ---------------------------------------------------------------------------------------------

/// A Rust type that one TraCI variable decodes into (tag included). Getters and subscriptions
/// share these decoders, so a value reads the same whichever way it arrived.
pub trait Decode: Sized {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError>;
}

impl Decode for f64 {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.typed_f64()
    }
}
impl Decode for i32 {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.typed_i32()
    }
}
impl Decode for u8 {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::UByte)?;
        r.u8()
    }
}
impl Decode for i8 {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::Byte)?;
        r.i8()
    }
}
impl Decode for String {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        Ok(r.typed_str()?.to_owned())
    }
}
impl Decode for Vec<String> {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::StringList)?;
        let mut out = Vec::new();
        r.string_list_into(&mut out)?;
        Ok(out)
    }
}
impl Decode for Vec<f64> {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        match r.value()? {
            Value::DoubleList(v) => Ok(v),
            other => Err(WireError::UnexpectedType {
                expected: TypeTag::DoubleList,
                got: other.tag(),
            }),
        }
    }
}
impl Decode for Position2D {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::Position2D)?;
        r.position2d()
    }
}
impl Decode for Position3D {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::Position3D)?;
        Ok(Position3D {
            x: r.f64()?,
            y: r.f64()?,
            z: r.f64()?,
        })
    }
}
impl Decode for LonLat {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::LonLat)?;
        Ok(LonLat {
            lon: r.f64()?,
            lat: r.f64()?,
        })
    }
}
impl Decode for RoadMapPosition {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::RoadMapPosition)?;
        Ok(RoadMapPosition {
            edge_id: r.str()?.to_owned(),
            pos: r.f64()?,
            lane_index: r.u8()?,
        })
    }
}
impl Decode for Color {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::Color)?;
        r.color()
    }
}
impl Decode for Polygon {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.expect_tag(TypeTag::Polygon)?;
        r.polygon()
    }
}
impl Decode for Value {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        r.value()
    }
}
/// Setters answer with a status only; their "value" is unit.
impl Decode for () {
    fn decode(_: &mut Reader<'_>) -> Result<Self, WireError> {
        Ok(())
    }
}

/// Decodes a whole byte slice as one `T`, rejecting trailing bytes.
pub fn decode_exact<T: Decode>(bytes: &[u8]) -> Result<T, WireError> {
    let mut r = Reader::new(bytes);
    let v = T::decode(&mut r)?;
    r.finish("value")?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_and_extended_commands_round_trip() {
        for payload_len in [0usize, 1, 252, 253, 254, 300] {
            let mut buf = vec![];
            write_command(&mut buf, 0xc4, |b| {
                b.extend(std::iter::repeat_n(7u8, payload_len))
            });
            let expected_len = if payload_len + 2 <= 255 {
                payload_len + 2
            } else {
                payload_len + 6
            };
            assert_eq!(buf.len(), expected_len, "payload {payload_len}");
            let mut r = Reader::new(&buf);
            let cmd = r.command().unwrap();
            assert_eq!(cmd.id, 0xc4);
            assert_eq!(cmd.payload.len(), payload_len);
            assert!(r.is_empty());
        }
    }

    #[test]
    fn invalid_lengths_are_errors() {
        assert!(matches!(
            Reader::new(&[1, 0xc4]).command(),
            Err(WireError::InvalidLength { .. })
        ));
        assert!(matches!(
            Reader::new(&[0, 0, 0, 0, 5, 0xc4]).command(),
            Err(WireError::InvalidLength { .. })
        ));
        assert!(matches!(
            split_message(&[0, 0, 0, 2]),
            Err(WireError::InvalidLength { .. })
        ));
        assert!(matches!(
            split_message(&[0xff, 0xff, 0xff, 0xff]),
            Err(WireError::TooLong { .. })
        ));
        // A negative string length.
        assert!(matches!(
            Reader::new(&[0xff, 0xff, 0xff, 0xff]).str(),
            Err(WireError::InvalidLength { .. })
        ));
    }

    #[test]
    fn nesting_is_bounded() {
        let mut buf = vec![];
        for _ in 0..(MAX_DEPTH + 1) {
            buf.put_compound(1);
        }
        buf.put_typed_i32(1);
        assert_eq!(
            Reader::new(&buf).value(),
            Err(WireError::TooDeep { limit: MAX_DEPTH })
        );
        assert_eq!(
            Reader::new(&buf).skip_value(),
            Err(WireError::TooDeep { limit: MAX_DEPTH })
        );
    }

    #[test]
    fn huge_counts_do_not_allocate() {
        // A string list claiming 16M entries in 8 bytes is incomplete, not an allocation.
        let buf = [0x0e, 0x00, 0xff, 0xff, 0xff, 0, 0, 0];
        assert!(matches!(
            Reader::new(&buf).value(),
            Err(WireError::Incomplete { .. })
        ));
    }
}
