//! The `points` command's CSV input and output.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use super::atomic::write_atomically;
use super::io::{flush, write_error};
use crate::error::{Error, Result};
use crate::film::AdaptiveMaps;

/// One row of a points file: the fields as written (echoed to the output) and their values.
#[derive(Clone, Debug, PartialEq)]
pub struct PointRow {
    /// The six fields, trimmed, as they appear in the input.
    pub fields: [String; 6],
    /// Position.
    pub p: Vec3,
    /// Unit normal (the given one, normalised).
    pub n: Vec3,
}

/// Reads rows `x,y,z,nx,ny,nz` from `path` ([`parse_points`]).
pub fn read_points(path: &Path) -> Result<Vec<PointRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_points(path, &text)
}

/// The lines of a points file that may hold a row or the header: not blank, not a `#`
/// comment. A caller can count them to size the job before parsing.
pub fn point_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines()
        .enumerate()
        .map(|(i, line)| (i + 1, line.trim()))
        .filter(|(_, line)| !line.is_empty() && !line.starts_with('#'))
}

/// Parses rows `x,y,z,nx,ny,nz` read from `path` (named in errors). A byte-order mark is
/// skipped; blank lines and lines starting with `#` are ignored; the first other line may be
/// a header (a line none of whose fields is a number). A malformed row, a line separated by
/// `;` or tabs instead of commas, a non-finite value, a zero normal or a file without rows is
/// an error naming the file and line.
pub fn parse_points(path: &Path, text: &str) -> Result<Vec<PointRow>> {
    let mut rows = Vec::new();
    let mut first = true;
    for (line_no, trimmed) in point_lines(text) {
        let err = |message: String| Error::Parse {
            path: path.to_owned(),
            line: line_no,
            message,
        };
        let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
        if fields.len() == 1
            && let Some(sep) = [(';', "`;`"), ('\t', "tabs")]
                .iter()
                .find(|(c, _)| trimmed.contains(*c))
                .map(|(_, name)| name)
        {
            return Err(err(format!(
                "fields separated by {sep}; a points file separates its fields by commas"
            )));
        }
        let values: Vec<Option<f32>> = fields.iter().map(|f| f.parse::<f32>().ok()).collect();
        if std::mem::take(&mut first) && fields.iter().all(|f| f.parse::<f64>().is_err()) {
            continue;
        }
        if fields.len() != 6 {
            return Err(err(format!(
                "expected 6 fields x,y,z,nx,ny,nz, found {}",
                fields.len()
            )));
        }
        let mut v = [0.0f32; 6];
        for (k, (value, field)) in values.iter().zip(&fields).enumerate() {
            match value {
                Some(x) if x.is_finite() => v[k] = *x,
                _ => {
                    return Err(err(format!(
                        "field {} `{field}` is not a finite number",
                        k + 1
                    )));
                }
            }
        }
        let n = unit_normal(Vec3::new(v[3], v[4], v[5]))
            .ok_or_else(|| err("the normal is zero".into()))?;
        rows.push(PointRow {
            fields: std::array::from_fn(|k| fields[k].to_owned()),
            p: Vec3::new(v[0], v[1], v[2]),
            n,
        });
    }
    if rows.is_empty() {
        return Err(Error::Parse {
            path: path.to_owned(),
            line: 0,
            message: "no rows x,y,z,nx,ny,nz".into(),
        });
    }
    Ok(rows)
}

/// `n` (finite) scaled to unit length; `None` only for the zero vector. A vector whose
/// squared length overflows or is subnormal in f32 (where its square root loses precision:
/// (3e-23, 0, 0) would come out of length 0.80) is first divided by its largest component.
fn unit_normal(n: Vec3) -> Option<Vec3> {
    let square = n.length_squared();
    if square >= f32::MIN_POSITIVE && square.is_finite() {
        return Some(n / square.sqrt());
    }
    let scale = n.abs().max_element();
    (scale > 0.0).then(|| {
        let m = n / scale;
        m / m.length()
    })
}

/// Writes the header `x,y,z,nx,ny,nz,obscurance` and one row per input row, in order, with the
/// obscurance in shortest round-trip form.
pub fn write_points(path: &Path, rows: &[PointRow], values: &[f32]) -> Result<()> {
    write_points_with(path, rows, values, None)
}

/// [`write_points`], with the columns `samples` and `half_width` after `obscurance` where the
/// points were sampled adaptively (`adaptive`, one entry per row).
pub fn write_points_with(
    path: &Path,
    rows: &[PointRow],
    values: &[f32],
    adaptive: Option<&AdaptiveMaps>,
) -> Result<()> {
    write_atomically(path, |w| {
        let e = write_error(path);
        match adaptive {
            None => writeln!(w, "x,y,z,nx,ny,nz,obscurance"),
            Some(_) => writeln!(w, "x,y,z,nx,ny,nz,obscurance,samples,half_width"),
        }
        .map_err(&e)?;
        for (i, (row, v)) in rows.iter().zip(values).enumerate() {
            match adaptive {
                None => writeln!(w, "{},{v}", row.fields.join(",")),
                Some(m) => {
                    let (n, h) = (m.samples[i], m.half_width[i]);
                    writeln!(w, "{},{v},{n},{h}", row.fields.join(","))
                }
            }
            .map_err(&e)?;
        }
        flush(w, path)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<PointRow>> {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("p.csv");
        std::fs::write(&path, text).expect("write");
        read_points(&path)
    }

    #[test]
    fn header_comments_and_rows() {
        let rows = read("# c\nx,y,z,nx,ny,nz\n1,2,3,0,0,2\n\n 4, 5 ,6,1,0,0\n").expect("ok");
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].n, Vec3::Z);
        assert_eq!(rows[1].fields[1], "5");
        assert_eq!(read("1,2,3,0,0,1\n").expect("ok").len(), 1);
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        for text in [
            "\u{feff}1,2,3,0,0,1\n",
            "\u{feff}x,y,z,nx,ny,nz\n1,2,3,0,0,1\n",
        ] {
            let rows = read(text).expect("ok");
            assert_eq!(rows.len(), 1, "{text:?}");
            assert_eq!(rows[0].fields[0], "1");
        }
    }

    #[test]
    fn large_and_tiny_normals_are_normalised_and_only_zero_is_refused() {
        for (n, want) in [
            ("0,1e30,0", Vec3::Y),
            ("0,0,-3e38", -Vec3::Z),
            ("1e-30,0,0", Vec3::X),
            ("3e-23,0,0", Vec3::X),
            ("0,0,2", Vec3::Z),
        ] {
            let rows = read(&format!("1,2,3,{n}\n")).expect(n);
            assert_eq!(rows[0].n, want, "{n}");
        }
        // A subnormal squared length: unit length and the right direction, to an ulp.
        let rows = read("1,2,3,0,4e-22,3e-22\n").expect("tiny");
        assert!(
            (rows[0].n - Vec3::new(0.0, 0.8, 0.6)).length() < 1e-6,
            "{}",
            rows[0].n
        );
        let err = read("1,2,3,0,0,0\n").unwrap_err().to_string();
        assert!(err.ends_with(":1: the normal is zero"), "{err}");
    }

    #[test]
    fn bad_rows_name_the_line() {
        for (text, needle) in [
            ("x,y,z,nx,ny,nz\n1,2,3,0,0,0\n", ":2: the normal is zero"),
            ("1,2,3,0,0,1\n1,2,3,0,1\n", ":2: expected 6 fields"),
            ("1,2,3,0,0,1\n1,2,nan,0,0,1\n", ":2: field 3 `nan`"),
            ("1,2,3,0,0,1\n1,2,abc,0,0,1\n", ":2: field 3 `abc`"),
            ("1;2;3;0;0;1\n", ":1: fields separated by `;`"),
            ("# c\n1\t2\t3\t0\t0\t1\n", ":2: fields separated by tabs"),
            (
                "x;y;z;nx;ny;nz\n1;2;3;0;0;1\n",
                ":1: fields separated by `;`",
            ),
            ("x,y,z,nx,ny,nz\n", "p.csv: no rows"),
            ("", "p.csv: no rows"),
        ] {
            let err = read(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{err} lacks {needle}");
        }
    }
}
