//! SRDF (MoveIt's Semantic Robot Description Format): the `<disable_collisions>` elements,
//! which turn the all-pairs self-collision check of MoveIt into the pairs worth checking.
//!
//! MoveIt checks every pair of links except those its allowed-collision matrix disables, and
//! the SRDF fills that matrix by link name (adjacent links, links that never or always touch).
//! [`Srdf::self_collision_pairs`] does the same for a [`Model`] whose segments name their links
//! ([`Model::segment_links`]): every pair of segments of different links, minus the disabled
//! link pairs. A link folded into another by a fixed joint keeps its name, so the SRDF's
//! entries for it (the Panda's hand and fingers) apply as written. Other SRDF elements
//! (groups, states, end effectors, virtual joints) are read past.

use crate::error::{Error, Result};
use crate::model::Model;
use quick_xml::events::Event;
use quick_xml::Reader;
use std::collections::HashSet;
use std::path::Path;

/// One `<disable_collisions link1=".." link2=".." reason=".."/>` element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DisabledCollision {
    pub link1: String,
    pub link2: String,
    /// The `reason` attribute (`Adjacent`, `Never`, `Default`, ...), if any.
    pub reason: Option<String>,
    /// Line of the element in the file (1-based).
    pub line: usize,
}

/// The parts of an SRDF that pumaga uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Srdf {
    /// The `name` attribute of `<robot>`.
    pub robot_name: Option<String>,
    /// The `<disable_collisions>` elements in file order.
    pub disabled: Vec<DisabledCollision>,
}

fn parse_err(file: &str, message: impl Into<String>) -> Error {
    Error::Parse {
        file: file.to_string(),
        message: message.into(),
    }
}

/// Parses SRDF text; `file` labels error messages (usually the path). Malformed XML, a root
/// element other than `<robot>` or a `<disable_collisions>` without `link1` or `link2` is an
/// error naming the file, the line and the element.
pub fn parse_srdf(text: &str, file: &str) -> Result<Srdf> {
    let line_of = |pos: u64| {
        let pos = (pos as usize).min(text.len());
        1 + text.as_bytes()[..pos]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
    };
    let mut reader = Reader::from_str(text);
    let mut robot_name = None;
    let mut disabled = Vec::new();
    let mut root_seen = false;
    loop {
        let start = reader.buffer_position();
        let event = reader.read_event().map_err(|e| {
            parse_err(
                file,
                format!(
                    "malformed XML at line {}: {e}",
                    line_of(reader.error_position())
                ),
            )
        })?;
        let e = match &event {
            Event::Start(e) | Event::Empty(e) => e,
            Event::Eof => break,
            _ => continue,
        };
        // The element starts after any whitespace the reader skipped.
        let skipped = text[(start as usize).min(text.len())..]
            .bytes()
            .take_while(u8::is_ascii_whitespace)
            .count();
        let line = line_of(start + skipped as u64);
        let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let attr = |key: &str| -> Result<Option<String>> {
            for a in e.attributes() {
                let a = a.map_err(|err| {
                    parse_err(
                        file,
                        format!("<{name}> at line {line}: malformed attribute: {err}"),
                    )
                })?;
                if a.key.as_ref() == key.as_bytes() {
                    let v = a
                        .decode_and_unescape_value(reader.decoder())
                        .map_err(|err| {
                            parse_err(
                                file,
                                format!("<{name}> at line {line}: attribute `{key}`: {err}"),
                            )
                        })?;
                    return Ok(Some(v.into_owned()));
                }
            }
            Ok(None)
        };
        if !root_seen {
            if name != "robot" {
                return Err(parse_err(
                    file,
                    format!("line {line}: the root element is <{name}>, an SRDF has <robot>"),
                ));
            }
            root_seen = true;
            robot_name = attr("name")?;
            continue;
        }
        if name == "disable_collisions" {
            let get = |key: &str| -> Result<String> {
                match attr(key)? {
                    Some(v) if !v.is_empty() => Ok(v),
                    _ => Err(parse_err(
                        file,
                        format!(
                            "<disable_collisions> at line {line}: attribute `{key}` is missing"
                        ),
                    )),
                }
            };
            disabled.push(DisabledCollision {
                link1: get("link1")?,
                link2: get("link2")?,
                reason: attr("reason")?,
                line,
            });
        }
    }
    if !root_seen {
        return Err(parse_err(file, "no <robot> element: not an SRDF"));
    }
    Ok(Srdf {
        robot_name,
        disabled,
    })
}

/// Reads and parses the SRDF file at `path` ([`parse_srdf`]).
pub fn load_srdf(path: impl AsRef<Path>) -> Result<Srdf> {
    let path = path.as_ref();
    let text = crate::fsio::read_input(path)?;
    parse_srdf(&text, &path.display().to_string())
}

impl Srdf {
    /// The self-collision pairs of `model` under this SRDF: all segment pairs (i < j, in
    /// increasing order) whose links differ and are not disabled. `known_links` are the link
    /// names of the robot description (the URDF's links, including those without geometry or
    /// outside the imported chain): an element naming another link is an error naming `file`,
    /// the element's line and the link. The model must name its segments' links.
    pub fn self_collision_pairs(
        &self,
        model: &Model,
        known_links: &[&str],
        file: &str,
    ) -> Result<Vec<(usize, usize)>> {
        let ns = model.segments.len();
        if model.segment_links.len() != ns {
            return Err(Error::invalid(
                "segment_links",
                format!("{} names for {ns} segments", model.segment_links.len()),
                "an SRDF applies only to a model whose segments name their links",
            ));
        }
        let known: HashSet<&str> = known_links.iter().copied().collect();
        let mut off: HashSet<(&str, &str)> = HashSet::with_capacity(self.disabled.len());
        for d in &self.disabled {
            for (key, l) in [("link1", &d.link1), ("link2", &d.link2)] {
                if !known.contains(l.as_str()) {
                    return Err(parse_err(
                        file,
                        format!(
                            "<disable_collisions> at line {}: {key} `{l}` is not a link of the \
                             robot",
                            d.line
                        ),
                    ));
                }
            }
            off.insert((d.link1.as_str(), d.link2.as_str()));
            off.insert((d.link2.as_str(), d.link1.as_str()));
        }
        let links = &model.segment_links;
        let mut pairs = Vec::new();
        for i in 0..ns {
            for j in i + 1..ns {
                let (a, b) = (links[i].as_str(), links[j].as_str());
                if a != b && !off.contains(&(a, b)) {
                    pairs.push((i, j));
                }
            }
        }
        Ok(pairs)
    }
}
