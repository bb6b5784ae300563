//! The reader of track files in the format of the TUM racetrack-database
//! (<https://github.com/TUMFTM/racetrack-database>):
//!
//! ```text
//! # x_m,y_m,w_tr_right_m,w_tr_left_m
//! -0.473164,0.749307,5.894,5.830
//! -3.182628,-3.451582,5.889,5.830
//! ```
//!
//! One point of the centre line per row: `x_m, y_m` (m), then the distance
//! from the centre line to the right and to the left edge of the road (m).
//! Fields are separated by commas, with optional spaces or tabs around them.
//! Lines whose first non-blank character is `#` are comments; blank lines are
//! skipped; `\r\n` line ends are accepted. A first row that names the four
//! columns (`x_m,y_m,w_tr_right_m,w_tr_left_m`, as a spreadsheet or
//! `pandas.to_csv` writes the header without `#`) is a header; one that
//! names them in another order is an error, since the columns are read by
//! position. For a track whose block gives the road's `width`
//! ([`parse_csv_with`]), rows of the centre line alone (`x_m, y_m`, a GPS
//! trace) are read too. Every error names the 1-based line and the column of the
//! offending field.
//!
//! Files are UTF-8 ([`decode`] gives the line and column of the first byte
//! that is not); a carriage return that does not end a line (a file with
//! the CR-only line ends of classic Mac OS reads as one line) and a `#`
//! after the start of a data row (comments take a line of their own) are
//! errors that say so.
//!
//! The reader checks each row on its own (four finite numbers, none beyond
//! [`MAX_METRES`] in size, positive widths); what concerns several points (repeats, count, the curve) is
//! checked when the track is built ([`Track::from_points`](crate::Track::from_points)).

use serde::{Deserialize, Serialize};

use crate::error::{At, TrackError};

/// The names of the four fields, in file order.
pub const FIELDS: [&str; 4] = ["x_m", "y_m", "w_tr_right_m", "w_tr_left_m"];

/// The largest size of a coordinate or width (m): more than any map
/// projection of the Earth needs (UTM northings stay below 1e7 m), and small
/// enough that the curve's squares and sums over its points stay finite.
pub const MAX_METRES: f64 = 1e8;

/// One point of a centre line with the road's extent to each side.
/// Serialized as `[x, y, right, left]`, the order of a file row.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 4]", into = "[f64; 4]")]
pub struct TrackPoint {
    /// X of the centre line (m).
    pub x: f64,
    /// Y of the centre line (m).
    pub y: f64,
    /// Distance from the centre line to the right edge (m, positive).
    pub right: f64,
    /// Distance from the centre line to the left edge (m, positive).
    pub left: f64,
}

impl From<[f64; 4]> for TrackPoint {
    fn from(a: [f64; 4]) -> TrackPoint {
        TrackPoint {
            x: a[0],
            y: a[1],
            right: a[2],
            left: a[3],
        }
    }
}

impl From<TrackPoint> for [f64; 4] {
    fn from(p: TrackPoint) -> [f64; 4] {
        [p.x, p.y, p.right, p.left]
    }
}

impl TrackPoint {
    /// Checks that the point is finite, within [`MAX_METRES`], and its
    /// widths positive; `columns`
    /// gives the column of each field when the point was read from a file.
    pub(crate) fn check(
        &self,
        point: usize,
        line: Option<usize>,
        columns: Option<[usize; 4]>,
    ) -> Result<(), TrackError> {
        let values: [f64; 4] = (*self).into();
        let at = |i: usize| At {
            point,
            line,
            column: columns.map(|c| c[i]),
        };
        for (i, v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(TrackError::NonFinite {
                    at: at(i),
                    field: FIELDS[i],
                });
            }
        }
        for (i, v) in values.iter().enumerate() {
            if v.abs() > MAX_METRES {
                return Err(TrackError::OutOfRange {
                    at: at(i),
                    field: FIELDS[i],
                    value: *v,
                });
            }
        }
        for i in [2, 3] {
            if values[i] <= 0.0 {
                return Err(TrackError::NonPositiveWidth {
                    at: at(i),
                    field: FIELDS[i],
                    value: values[i],
                });
            }
        }
        Ok(())
    }
}

/// The points of a track file, with the line each came from.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvPoints {
    /// The points, in file order.
    pub points: Vec<TrackPoint>,
    /// The 1-based line of each point.
    pub lines: Vec<usize>,
}

/// The text of a track file's bytes, or, when they are not UTF-8, a
/// [`TrackError::Syntax`] at the line and column (in characters) of the
/// first byte that is not, naming the byte and its offset in the file.
pub fn decode(bytes: &[u8]) -> Result<&str, TrackError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => Ok(text),
        Err(e) => {
            let at = e.valid_up_to();
            let valid = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
            let start = valid.rfind('\n').map_or(0, |i| i + 1);
            let byte = bytes.get(at).copied().unwrap_or_default();
            Err(TrackError::Syntax {
                line: valid.matches('\n').count() + 1,
                column: valid[start..].chars().count() + 1,
                message: format!(
                    "the file is not UTF-8: byte 0x{byte:02X} (at byte {at} of the file) is not valid UTF-8 (the file is likely Latin-1 or Windows-1252): save it as UTF-8"
                ),
            })
        }
    }
}

/// Reads a track file's text. Checks every row (four fields, finite
/// numbers, positive widths); the first bad row is the error.
pub fn parse_csv(text: &str) -> Result<CsvPoints, TrackError> {
    parse_csv_with(text, None)
}

/// [`parse_csv`] for a track whose road is `width` wide everywhere (the
/// track block's `width`, which replaces the file's widths): rows of the
/// centre line alone, `x_m, y_m`, are read as well (a GPS trace), with
/// `width / 2` on each side.
pub fn parse_csv_with(text: &str, width: Option<f64>) -> Result<CsvPoints, TrackError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = CsvPoints {
        points: Vec::new(),
        lines: Vec::new(),
    };
    for (i, raw) in text.split('\n').enumerate() {
        let line = i + 1;
        let row = raw.strip_suffix('\r').unwrap_or(raw);
        // A CR followed by more text on the line: the lines end with CR
        // alone, and the whole file (or the rest of it) reads as one line.
        if let Some(cr) = row
            .match_indices('\r')
            .map(|(k, _)| k)
            .find(|&k| !row[k + 1..].trim().is_empty())
        {
            return Err(TrackError::Syntax {
                line,
                column: row[..cr].chars().count() + 1,
                message: "a carriage return (CR) inside a line: the file's lines seem to end with CR alone (classic Mac OS line ends), so the file reads as one line; save it with LF or CRLF line ends".into(),
            });
        }
        let trimmed = row.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        if out.points.is_empty() && header(row, line)? {
            continue;
        }
        let (point, columns) = parse_row(row, line, width)?;
        point.check(out.points.len(), Some(line), Some(columns))?;
        out.points.push(point);
        out.lines.push(line);
    }
    Ok(out)
}

/// Whether the first row `row` is a header naming the four columns in file
/// order ([`FIELDS`]), or the first two (a file of the centre line alone);
/// the four names in another order are an error, any other row is not a
/// header (and is read as data).
fn header(row: &str, line: usize) -> Result<bool, TrackError> {
    let names: Vec<&str> = row.split(',').map(str::trim).collect();
    if names == FIELDS || names == FIELDS[..2] {
        return Ok(true);
    }
    let mut sorted = names.clone();
    sorted.sort_unstable();
    let mut want = FIELDS;
    want.sort_unstable();
    if sorted == want {
        let first = names.iter().zip(FIELDS).position(|(a, b)| *a != b);
        let field = first.unwrap_or(0);
        let start: usize = row.split(',').take(field).map(|f| f.len() + 1).sum();
        let lead = row[start..].len() - row[start..].trim_start().len();
        return Err(TrackError::Syntax {
            line,
            column: row[..start + lead].chars().count() + 1,
            message: format!(
                "the header names the columns in another order: the columns are read by \
                 position, as `{}`; reorder the columns (and the header)",
                FIELDS.join(",")
            ),
        });
    }
    Ok(false)
}

/// The hint for a field that holds several fields under another separator
/// (a spreadsheet's CSV in a locale whose list separator is `;`, or a
/// table of tabs or spaces).
fn separator_hint(field: &str) -> Option<String> {
    let by = if field.contains(';') {
        "semicolons"
    } else if field.contains('\t') {
        "tabs"
    } else if field.split_whitespace().count() > 1 {
        "spaces"
    } else {
        return None;
    };
    Some(format!(
        " (the fields are separated by commas, and this row's by {by}: save the file with \
         commas between the fields and points in the numbers)"
    ))
}

/// One data row: four numbers and the column of each; with `width`, two
/// numbers (the centre line alone) are a row too, `width / 2` to each side
/// (the columns of the widths are then those of `y_m`).
fn parse_row(
    row: &str,
    line: usize,
    width: Option<f64>,
) -> Result<(TrackPoint, [usize; 4]), TrackError> {
    if let Some(k) = row.find('#') {
        return Err(TrackError::Syntax {
            line,
            column: row[..k].chars().count() + 1,
            message: "a comment after the numbers of a row: a comment takes a line of its own, starting with `#`".into(),
        });
    }
    let mut values = [0.0; 4];
    let mut columns = [0; 4];
    let mut start = 0; // byte offset of the current field
    let mut count = 0;
    for field in row.split(',') {
        let lead = field.len() - field.trim_start().len();
        let column = row[..start + lead].chars().count() + 1;
        if count == 4 {
            return Err(TrackError::Syntax {
                line,
                column,
                message: format!(
                    "expected 4 fields ({}), found {}",
                    FIELDS.join(", "),
                    row.split(',').count()
                ),
            });
        }
        let t = field.trim();
        let v = t.parse::<f64>().map_err(|_| TrackError::Syntax {
            line,
            column,
            message: if t.is_empty() {
                format!("expected a number for `{}`, found nothing", FIELDS[count])
            } else {
                format!(
                    "expected a number for `{}`, found `{}`{}",
                    FIELDS[count],
                    t,
                    if let Some(hint) = separator_hint(t) {
                        hint
                    } else if count == 0 && t.starts_with(|c: char| c.is_alphabetic()) {
                        " (comment lines start with `#`; a header row names the columns \
                         `x_m,y_m,w_tr_right_m,w_tr_left_m`)"
                            .into()
                    } else {
                        String::new()
                    }
                )
            },
        })?;
        values[count] = v;
        columns[count] = column;
        count += 1;
        start += field.len() + 1;
    }
    if let (2, Some(w)) = (count, width) {
        values[2] = w / 2.0;
        values[3] = w / 2.0;
        columns[2] = columns[1];
        columns[3] = columns[1];
        count = 4;
    }
    if count < 4 {
        let hint = match count {
            2 => " (a file of the centre line alone needs the road's `width` in its track block)",
            _ => "",
        };
        return Err(TrackError::Syntax {
            line,
            column: row.trim_end().chars().count() + 1,
            message: format!(
                "expected 4 fields ({}), found {count}{hint}",
                FIELDS.join(", ")
            ),
        });
    }
    Ok((values.into(), columns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_line_alone_reads_with_the_tracks_width() {
        let c = parse_csv_with("x_m,y_m\n1,2\n3,4,5,6\n", Some(8.0)).unwrap();
        assert_eq!(c.lines, vec![2, 3]);
        assert_eq!((c.points[0].left, c.points[0].right), (4.0, 4.0));
        assert_eq!((c.points[1].left, c.points[1].right), (6.0, 5.0));
        let e = parse_csv("1,2\n").unwrap_err();
        assert!(e.to_string().contains("needs the road's `width`"), "{e}");
        assert!(parse_csv_with("1\n", Some(8.0)).is_err());
    }

    #[test]
    fn a_header_without_hash_names_the_columns() {
        let c = parse_csv("x_m, y_m,w_tr_right_m ,w_tr_left_m\r\n1,2,3,4\n5,6,7,8\n").unwrap();
        assert_eq!(c.lines, vec![2, 3]);
        assert_eq!(c.points[0].x, 1.0);
        // Only the first row may be a header: the names again are data.
        let e = parse_csv(
            "x_m,y_m,w_tr_right_m,w_tr_left_m\n1,2,3,4\nx_m,y_m,w_tr_right_m,w_tr_left_m\n",
        )
        .unwrap_err();
        assert_eq!(e.at().and_then(|a| a.line), Some(3));
        // The names in another order: the widths would be swapped.
        let e = parse_csv("# TUM\nx_m,y_m,w_tr_left_m,w_tr_right_m\n1,2,3,4\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrackError::Syntax {
                    line: 2,
                    column: 9,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("another order"), "{e}");
        // Other words are not a header, and the error says what one is.
        let e = parse_csv("x,y,right,left\n1,2,3,4\n").unwrap_err();
        assert!(e.to_string().contains("a header row names"), "{e}");
    }

    #[test]
    fn rows_comments_and_spaces() {
        let c = parse_csv("# x_m,y_m,w_tr_right_m,w_tr_left_m\n1,2,3,4\n\n  5 , 6,\t7 ,8.5\r\n")
            .unwrap();
        assert_eq!(c.lines, vec![2, 4]);
        assert_eq!(
            c.points[1],
            TrackPoint {
                x: 5.0,
                y: 6.0,
                right: 7.0,
                left: 8.5
            }
        );
    }

    #[test]
    fn columns_of_errors() {
        let e = parse_csv("1,2,3,4\n1, x,3,4\n").unwrap_err();
        assert_eq!(e.at().and_then(|a| a.line), Some(2));
        assert_eq!(e.at().and_then(|a| a.column), Some(4));
        let e = parse_csv("1,2,3\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrackError::Syntax {
                    line: 1,
                    column: 6,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = parse_csv("1,2,3,4,5\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrackError::Syntax {
                    line: 1,
                    column: 9,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = parse_csv("1,2,3,inf\n").unwrap_err();
        assert!(matches!(
            e,
            TrackError::NonFinite {
                field: "w_tr_left_m",
                ..
            }
        ));
        let e = parse_csv("1,2,-3,4\n").unwrap_err();
        assert_eq!(e.at().and_then(|a| a.column), Some(5));
    }
}
