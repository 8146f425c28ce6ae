//! The `points` command's CSV input and output.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use super::{flush, write_atomically, write_error};
use crate::error::{Error, Result};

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

/// Reads rows `x,y,z,nx,ny,nz`. Blank lines and lines starting with `#` are ignored; the first
/// other line may be a header (a line none of whose fields is a number). A malformed row, a
/// non-finite value or a zero normal is an error naming the file and line.
pub fn read_points(path: &Path) -> Result<Vec<PointRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut rows = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let err = |message: String| Error::Parse {
            path: path.to_owned(),
            line: i + 1,
            message,
        };
        let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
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
        let n = Vec3::new(v[3], v[4], v[5]);
        let len = n.length();
        if !(len > 0.0 && len.is_finite()) {
            return Err(err("the normal is zero".into()));
        }
        rows.push(PointRow {
            fields: std::array::from_fn(|k| fields[k].to_owned()),
            p: Vec3::new(v[0], v[1], v[2]),
            n: n / len,
        });
    }
    Ok(rows)
}

/// Writes the header `x,y,z,nx,ny,nz,obscurance` and one row per input row, in order, with the
/// obscurance in shortest round-trip form.
pub fn write_points(path: &Path, rows: &[PointRow], values: &[f32]) -> Result<()> {
    write_atomically(path, |w| {
        let e = write_error(path);
        writeln!(w, "x,y,z,nx,ny,nz,obscurance").map_err(&e)?;
        for (row, v) in rows.iter().zip(values) {
            writeln!(w, "{},{v}", row.fields.join(",")).map_err(&e)?;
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
    fn bad_rows_name_the_line() {
        for (text, needle) in [
            ("x,y,z,nx,ny,nz\n1,2,3,0,0,0\n", ":2: the normal is zero"),
            ("1,2,3,0,0,1\n1,2,3,0,1\n", ":2: expected 6 fields"),
            ("1,2,3,0,0,1\n1,2,nan,0,0,1\n", ":2: field 3 `nan`"),
            ("1,2,3,0,0,1\n1,2,abc,0,0,1\n", ":2: field 3 `abc`"),
        ] {
            let err = read(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{err} lacks {needle}");
        }
    }
}
