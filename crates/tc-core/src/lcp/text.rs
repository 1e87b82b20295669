//! A plain-text LCP file, the format of the stored corpus
//! (`crates/tc-core/tests/data/lcp/`, like Siconos' `test/data`):
//!
//! ```text
//! # comment lines: where the problem comes from
//! expect: solved            (or: failure <kind>, e.g. failure cycling)
//! n 3 groups 1
//! M
//! <n rows of n numbers>
//! r
//! <n numbers>
//! groups
//! <one "leader follower" pair per line>
//! ```
//!
//! Numbers are written with `{:e}` (shortest round-trip form), so a file
//! reproduces the problem bit for bit.

use faer::Mat;

/// An LCP read from text, with what it is expected to give.
#[derive(Debug, Clone)]
pub struct LcpFile {
    pub m: Mat<f64>,
    pub r: Vec<f64>,
    pub groups: Vec<(usize, usize)>,
    /// "solved", or "failure <kind>".
    pub expect: String,
    /// The comment lines, without their `# `.
    pub comments: Vec<String>,
}

/// The text of an LCP file.
pub fn write(m: &Mat<f64>, r: &[f64], groups: &[(usize, usize)], expect: &str, comments: &[&str]) -> String {
    let n = r.len();
    let mut out = String::new();
    for c in comments {
        out += &format!("# {c}\n");
    }
    out += &format!("expect: {expect}\nn {n} groups {}\nM\n", groups.len());
    for i in 0..n {
        out += &(0..n).map(|j| format!("{:e}", m[(i, j)])).collect::<Vec<_>>().join(" ");
        out += "\n";
    }
    out += "r\n";
    out += &r.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(" ");
    out += "\ngroups\n";
    for (a, b) in groups {
        out += &format!("{a} {b}\n");
    }
    out
}

/// Parses an LCP file; the error names the line.
pub fn read(text: &str) -> Result<LcpFile, String> {
    let mut comments = Vec::new();
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        if let Some(c) = l.strip_prefix('#') {
            comments.push(c.trim().to_string());
            None
        } else if l.trim().is_empty() {
            None
        } else {
            Some((i + 1, l.trim()))
        }
    });
    let mut next = |what: &str| lines.next().ok_or_else(|| format!("unexpected end of file (expected {what})"));
    let (ln, l) = next("expect:")?;
    let expect = l.strip_prefix("expect:").ok_or_else(|| format!("line {ln}: expected 'expect: ...'"))?.trim().to_string();
    let (ln, l) = next("the size line")?;
    let head: Vec<&str> = l.split_whitespace().collect();
    let parse_usize = |s: &str, ln: usize| s.parse::<usize>().map_err(|e| format!("line {ln}: {e}"));
    if head.len() != 4 || head[0] != "n" || head[2] != "groups" {
        return Err(format!("line {ln}: expected 'n <n> groups <g>'"));
    }
    let (n, ng) = (parse_usize(head[1], ln)?, parse_usize(head[3], ln)?);
    let floats = |l: &str, ln: usize, count: usize| -> Result<Vec<f64>, String> {
        let v: Vec<f64> =
            l.split_whitespace().map(|x| x.parse::<f64>().map_err(|e| format!("line {ln}: {e}"))).collect::<Result<_, _>>()?;
        if v.len() != count {
            return Err(format!("line {ln}: {} numbers, expected {count}", v.len()));
        }
        Ok(v)
    };
    let (ln, l) = next("M")?;
    if l != "M" {
        return Err(format!("line {ln}: expected 'M'"));
    }
    let mut rows = Vec::with_capacity(n);
    for _ in 0..n {
        let (ln, l) = next("a row of M")?;
        rows.push(floats(l, ln, n)?);
    }
    let (ln, l) = next("r")?;
    if l != "r" {
        return Err(format!("line {ln}: expected 'r'"));
    }
    let (ln, l) = next("the entries of r")?;
    let r = floats(l, ln, n)?;
    let (ln, l) = next("groups")?;
    if l != "groups" {
        return Err(format!("line {ln}: expected 'groups'"));
    }
    let mut groups = Vec::with_capacity(ng);
    for _ in 0..ng {
        let (ln, l) = next("a group")?;
        let v: Vec<&str> = l.split_whitespace().collect();
        if v.len() != 2 {
            return Err(format!("line {ln}: expected 'leader follower'"));
        }
        groups.push((parse_usize(v[0], ln)?, parse_usize(v[1], ln)?));
    }
    Ok(LcpFile { m: Mat::from_fn(n, n, |i, j| rows[i][j]), r, groups, expect, comments })
}
