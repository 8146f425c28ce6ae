//! The PLY header: format, elements and their properties, where the body starts.

/// A scalar type of a PLY property, by either of its names (`uchar` or `uint8`, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(word: &[u8]) -> Option<Scalar> {
        Some(match word {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Bytes in a binary file.
    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// What one property of an element holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// One value.
    Scalar(Scalar),
    /// A count (of an integer type), then that many items.
    List { count: Scalar, item: Scalar },
}

/// A property of an element.
#[derive(Clone, Debug)]
pub(super) struct Property {
    pub(super) name: String,
    pub(super) kind: Kind,
}

/// An element: its name, how many the body holds, its properties in order.
#[derive(Clone, Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) properties: Vec<Property>,
    /// The header line (1-based) declaring it.
    pub(super) line: usize,
}

impl Element {
    /// The least bytes one item takes in a binary body (lists counted empty).
    pub(super) fn min_binary_size(&self) -> usize {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }

    /// The index of the property called `name`.
    pub(super) fn property(&self, name: &str) -> Option<usize> {
        self.properties.iter().position(|p| p.name == name)
    }
}

/// How the body is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

/// A parsed header.
#[derive(Clone, Debug)]
pub(super) struct Header {
    pub(super) encoding: Encoding,
    pub(super) elements: Vec<Element>,
    /// The byte offset where the body starts.
    pub(super) body: usize,
    /// The 1-based line the body starts on (for ASCII messages).
    pub(super) body_line: usize,
    /// Header lines ignored, one message each.
    pub(super) warnings: Vec<String>,
}

/// Parses the header of the PLY `bytes`. An error gives the 1-based header line (0 for the
/// whole header) and what is wrong. Lines end with LF, CR LF or CR (as the first line does);
/// unknown keywords are ignored with a warning, as Blender ignores them.
pub(super) fn parse(bytes: &[u8]) -> Result<Header, (usize, String)> {
    let malformed = |line: usize, what: String| (line, format!("malformed PLY header: {what}"));
    let lone_cr = bytes.get(3) == Some(&b'\r') && bytes.get(4) != Some(&b'\n');
    let separator = if lone_cr { b'\r' } else { b'\n' };
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut warnings = Vec::new();
    let mut start = 0;
    let mut number = 0;
    while start < bytes.len() {
        number += 1;
        let end = bytes[start..]
            .iter()
            .position(|&b| b == separator)
            .map_or(bytes.len(), |n| start + n);
        let line = &bytes[start..end];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let next = (end + 1).min(bytes.len());
        let words: Vec<&[u8]> = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty())
            .collect();
        let text = |w: &[u8]| String::from_utf8_lossy(w).into_owned();
        if number == 1 {
            if words != [b"ply"] {
                return Err(malformed(1, "the first line must be `ply`".into()));
            }
            start = next;
            continue;
        }
        match words.as_slice() {
            [] | [b"comment", ..] | [b"obj_info", ..] => {}
            [b"end_header"] => {
                if end == bytes.len() {
                    return Err(malformed(
                        number,
                        "`end_header` is not followed by a line end".into(),
                    ));
                }
                let encoding = encoding
                    .ok_or_else(|| malformed(0, "no `format` line before `end_header`".into()))?;
                return Ok(Header {
                    encoding,
                    elements,
                    body: next,
                    body_line: number + 1,
                    warnings,
                });
            }
            [b"format", kind, version] => {
                if encoding.is_some() {
                    return Err(malformed(number, "a second `format` line".into()));
                }
                encoding = Some(match *kind {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::LittleEndian,
                    b"binary_big_endian" => Encoding::BigEndian,
                    other => {
                        return Err(malformed(
                            number,
                            format!(
                                "unknown format `{}` (ascii, binary_little_endian or binary_big_endian)",
                                text(other)
                            ),
                        ));
                    }
                });
                if !matches!(*version, b"1.0" | b"1") {
                    return Err(malformed(
                        number,
                        format!("unsupported version `{}` (1.0)", text(version)),
                    ));
                }
            }
            [b"format", ..] => {
                return Err(malformed(
                    number,
                    "the format line must be `format ascii|binary_little_endian|binary_big_endian 1.0`"
                        .into(),
                ));
            }
            [b"element", name, count] => {
                let count = std::str::from_utf8(count)
                    .ok()
                    .and_then(|c| c.parse::<u64>().ok())
                    .ok_or_else(|| {
                        malformed(
                            number,
                            format!("element count `{}` is not a whole number", text(count)),
                        )
                    })?;
                elements.push(Element {
                    name: text(name),
                    count,
                    properties: Vec::new(),
                    line: number,
                });
            }
            [b"element", ..] => {
                return Err(malformed(
                    number,
                    "an element line must be `element NAME COUNT`".into(),
                ));
            }
            [b"property", rest @ ..] => {
                let Some(element) = elements.last_mut() else {
                    return Err(malformed(number, "a property before any element".into()));
                };
                let scalar = |w: &[u8]| {
                    Scalar::parse(w).ok_or_else(|| {
                        malformed(number, format!("unknown property type `{}`", text(w)))
                    })
                };
                let (name, kind) = match rest {
                    [b"list", count, item, name] => {
                        let count = scalar(count)?;
                        if !count.is_integer() {
                            return Err(malformed(
                                number,
                                "a list's count type must be an integer type".into(),
                            ));
                        }
                        (
                            name,
                            Kind::List {
                                count,
                                item: scalar(item)?,
                            },
                        )
                    }
                    [ty, name] if *ty != b"list" => (name, Kind::Scalar(scalar(ty)?)),
                    _ => {
                        return Err(malformed(
                            number,
                            "a property line must be `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME`"
                                .into(),
                        ));
                    }
                };
                element.properties.push(Property {
                    name: text(name),
                    kind,
                });
            }
            [word, ..] => warnings.push(format!(
                "PLY header line {number}: unknown keyword `{}` ignored",
                text(word)
            )),
        }
        start = next;
    }
    Err(malformed(
        0,
        "no `end_header` line (the header is truncated)".into(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_give_elements_types_and_the_body_offset() {
        let text = b"ply\r\nformat binary_big_endian 1.0\r\ncomment x\r\nelement vertex 3\r\n\
            property float32 x\r\nproperty list uint8 int face\r\nelement edge 0\r\nend_header\r\nBODY";
        let header = parse(text).unwrap();
        assert_eq!(header.encoding, Encoding::BigEndian);
        assert_eq!(&text[header.body..], b"BODY");
        assert_eq!(header.body_line, 9);
        assert_eq!(header.elements.len(), 2);
        let vertex = &header.elements[0];
        assert_eq!(
            (vertex.name.as_str(), vertex.count, vertex.line),
            ("vertex", 3, 4)
        );
        assert_eq!(vertex.properties[0].kind, Kind::Scalar(Scalar::F32));
        assert_eq!(
            vertex.properties[1].kind,
            Kind::List {
                count: Scalar::U8,
                item: Scalar::I32
            }
        );
        assert_eq!(vertex.min_binary_size(), 5);
        let lone_cr = parse(b"ply\rformat ascii 1.0\rend_header\r1 2").unwrap();
        assert_eq!(
            &b"ply\rformat ascii 1.0\rend_header\r1 2"[lone_cr.body..],
            b"1 2"
        );
    }

    #[test]
    fn bad_headers_name_their_line() {
        let cases: [(&[u8], usize, &str); 8] = [
            (
                b"ply\nformat ascii 1.0\nelement vertex 3\n",
                0,
                "no `end_header` line",
            ),
            (
                b"ply\nformat ascii 2.0\nend_header\n",
                2,
                "unsupported version `2.0`",
            ),
            (
                b"ply\nformat utf8 1.0\nend_header\n",
                2,
                "unknown format `utf8`",
            ),
            (
                b"ply\nformat ascii 1.0\nproperty float x\nend_header\n",
                3,
                "a property before",
            ),
            (
                b"ply\nformat ascii 1.0\nelement v -1\nend_header\n",
                3,
                "`-1` is not a whole",
            ),
            (
                b"ply\nformat ascii 1.0\nelement v 1\nproperty list float int i\nend_header\n",
                4,
                "count type must be an integer",
            ),
            (
                b"ply\nformat ascii 1.0\nelement v 1\nproperty half x\nend_header\n",
                4,
                "unknown property type `half`",
            ),
            (b"ply\nelement v 1\nend_header\n", 0, "no `format` line"),
        ];
        for (text, line, what) in cases {
            let (l, message) = parse(text).unwrap_err();
            assert_eq!(l, line, "{message}");
            assert!(message.starts_with("malformed PLY header: "), "{message}");
            assert!(message.contains(what), "{message}");
        }
        let header = parse(b"ply\nformat ascii 1.0\nCreated by x\nend_header\n").unwrap();
        assert_eq!(
            header.warnings,
            ["PLY header line 3: unknown keyword `Created` ignored"]
        );
    }
}
