//! The README blocks that show a table: a line `<!-- results:NAME -->`, the table's text, and
//! a line `<!-- /results -->`.

use std::path::PathBuf;

use super::{Difference, Table, first_difference};

const OPEN: &str = "<!-- results:";
const CLOSE: &str = "<!-- /results -->";

/// A block of a README: its table's name and the byte range of its body.
struct Block<'a> {
    name: &'a str,
    /// 1-based line of the opening marker.
    line: usize,
    body: std::ops::Range<usize>,
}

/// The blocks of `text`, or the first malformed marker (its line and what is wrong).
fn blocks(text: &str) -> Result<Vec<Block<'_>>, (usize, String)> {
    let mut out = Vec::new();
    let mut open: Option<(&str, usize, usize)> = None;
    let mut offset = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let trimmed = line.trim_end();
        let start = offset;
        offset += line.len();
        if let Some(rest) = trimmed.strip_prefix(OPEN) {
            let Some(name) = rest.strip_suffix(" -->").map(str::trim) else {
                return Err((i + 1, format!("`{trimmed}` does not end in ` -->`")));
            };
            if let Some((prev, l, _)) = open {
                return Err((
                    l,
                    format!("block `{prev}` is not closed before line {}", i + 1),
                ));
            }
            open = Some((name, i + 1, offset));
        } else if trimmed == CLOSE {
            let Some((name, l, body)) = open.take() else {
                return Err((i + 1, format!("`{CLOSE}` without an opening marker")));
            };
            out.push(Block {
                name,
                line: l,
                body: body..start,
            });
        }
    }
    match open {
        Some((name, l, _)) => Err((l, format!("block `{name}` is never closed"))),
        None => Ok(out),
    }
}

/// `text` with every block's body replaced by its table.
pub(super) fn fill(text: &str, file: &str, tables: &[Table]) -> anyhow::Result<String> {
    let found = blocks(text).map_err(|(l, e)| anyhow::anyhow!("{file}:{l}: {e}"))?;
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for b in found {
        let t = tables.iter().find(|t| t.name == b.name).ok_or_else(|| {
            anyhow::anyhow!(
                "{file}:{}: no table `{}` ({})",
                b.line,
                b.name,
                names(tables)
            )
        })?;
        out.push_str(&text[at..b.body.start]);
        out.push_str(&t.text);
        at = b.body.end;
    }
    out.push_str(&text[at..]);
    Ok(out)
}

/// Every block of `text` whose body is not its table.
pub(super) fn compare(text: &str, file: &str, tables: &[Table]) -> Vec<Difference> {
    let diff = |table: &str, detail: String| Difference {
        file: PathBuf::from(file),
        table: table.to_string(),
        detail,
    };
    let found = match blocks(text) {
        Ok(b) => b,
        Err((l, e)) => return vec![diff("?", format!("line {l}: {e}"))],
    };
    found
        .iter()
        .filter_map(|b| match tables.iter().find(|t| t.name == b.name) {
            None => Some(diff(
                b.name,
                format!("line {}: no such table ({})", b.line, names(tables)),
            )),
            Some(t) => first_difference(&t.text, &text[b.body.clone()])
                .map(|d| diff(b.name, format!("block at line {}: {d}", b.line))),
        })
        .collect()
}

fn names(tables: &[Table]) -> String {
    let n: Vec<&str> = tables.iter().map(|t| t.name.as_str()).collect();
    format!("tables: {}", n.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables() -> Vec<Table> {
        vec![Table {
            name: "t".into(),
            text: "| a |\n|---|\n| 1.000 |\n".into(),
        }]
    }

    #[test]
    fn fill_then_compare_agree_and_an_edit_is_found() {
        let readme = "intro\n<!-- results:t -->\nold\n<!-- /results -->\nend\n";
        let filled = fill(readme, "R.md", &tables()).unwrap();
        assert_eq!(
            filled,
            "intro\n<!-- results:t -->\n| a |\n|---|\n| 1.000 |\n<!-- /results -->\nend\n"
        );
        assert!(compare(&filled, "R.md", &tables()).is_empty());
        let edited = filled.replace("1.000", "1.001");
        let d = compare(&edited, "R.md", &tables());
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].table, "t");
        assert!(
            d[0].detail.contains("line 3 of the table is `| 1.001 |`"),
            "{}",
            d[0].detail
        );
        assert!(!compare(readme, "R.md", &tables()).is_empty());
    }

    #[test]
    fn malformed_markers_are_named() {
        let unclosed = "<!-- results:t -->\n| a |\n";
        assert!(
            fill(unclosed, "R.md", &tables())
                .unwrap_err()
                .to_string()
                .contains("R.md:1")
        );
        let unknown = "<!-- results:u -->\n<!-- /results -->\n";
        let d = compare(unknown, "R.md", &tables());
        assert_eq!(d[0].table, "u");
    }
}
