use std::io::{Read, Write};

use serde::{Deserialize, Serialize};

use super::check::{CheckOptions, FieldNames, PileError, PileReport, check_versioned};
use super::import::ImportFormat;
use super::recipe::Recipe;
use super::types::{Contact, Disk, Origin, Pile, RunInfo};
use crate::law::ContactLaw;
use crate::math::Real;

/// The `format` tag of a pile file.
pub const FORMAT: &str = "isopile-pile";
/// The pile-file version this build writes; it reads this one and every
/// earlier one.
///
/// - Version 2: `law` holds the friction (`"friction": "none"` or
///   `"infinite"`) beside k_n, k_t, gamma_n, gamma_t, and `origin` says
///   where the pile came from: `{"kind": "settled", "scene": {n, width,
///   init, seed}, "settle": {dynamics, gamma, dt, stop_ke, max_time, stop,
///   finish, finish_from, integrator, implicit_tol}, "run": {...}}` or
///   `{"kind": "imported", "format", "source", "warnings"}`.
/// - Version 1: a flat `scene` (the keys of a scene file, [`Recipe`]), a
///   `law` without friction (the scene's) and a `run`; an imported pile
///   had a stand-in scene and `run.stop_rule` saying it was imported.
pub const VERSION: u32 = 2;

/// A version-2 pile file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PileDoc {
    format: String,
    version: u32,
    isopile_version: String,
    width: Real,
    law: ContactLaw,
    origin: Origin,
    floor: Vec<Disk>,
    mobile: Vec<Disk>,
    contacts: Vec<Contact>,
}

/// The contact law of a version-1 file: the friction was the scene's.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LawV1 {
    k_n: Real,
    k_t: Real,
    gamma_n: Real,
    gamma_t: Real,
}

/// A version-1 pile file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PileDocV1 {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    version: u32,
    isopile_version: String,
    width: Real,
    scene: Recipe,
    law: LawV1,
    run: RunInfo,
    floor: Vec<Disk>,
    mobile: Vec<Disk>,
    contacts: Vec<Contact>,
}

/// What version 1 wrote at the start of an imported pile's
/// `run.stop_rule`, before the format's description.
const V1_IMPORTED: &str = "imported from a ";

impl PileDocV1 {
    /// The pile this file holds, and the recipe its checks are made
    /// against. An imported pile (its `run.stop_rule` says so) has an
    /// [`Origin::Imported`] with no source and no warnings (version 1
    /// kept neither); a settled one takes its scene and settle parameters
    /// from the recipe (the stop rule was always the default).
    fn into_pile(self) -> (Pile, Recipe) {
        let r = self.scene;
        let law = ContactLaw {
            friction: r.friction,
            k_n: self.law.k_n,
            k_t: self.law.k_t,
            gamma_n: self.law.gamma_n,
            gamma_t: self.law.gamma_t,
        };
        let imported = self.run.stop_rule.strip_prefix(V1_IMPORTED).and_then(|f| {
            [
                ("LAMMPS text dump", ImportFormat::LammpsDump),
                ("LAMMPS data file", ImportFormat::LammpsData),
                ("CSV", ImportFormat::Csv),
            ]
            .into_iter()
            .find(|(name, _)| f.starts_with(name))
            .map(|(_, format)| format)
        });
        let origin = match imported {
            Some(format) => Origin::Imported {
                format,
                source: None,
                warnings: Vec::new(),
            },
            None => Origin::Settled {
                scene: r.scene(),
                settle: r.settle_params(),
                run: self.run,
            },
        };
        let pile = Pile {
            width: self.width,
            floor: self.floor,
            mobile: self.mobile,
            contacts: self.contacts,
            law,
            origin,
            isopile_version: self.isopile_version,
        };
        (pile, r)
    }
}

#[derive(Deserialize)]
struct Header {
    format: Option<serde_json::Value>,
    version: Option<serde_json::Value>,
}

/// Write a pile as a version-2 JSON document, one disk or contact per line.
///
/// Floats are written in their shortest round-trip form, so
/// [`read_pile`] gives back exactly the same numbers, and the same pile
/// always gives the same bytes.
///
/// The pile is checked first as [`read_pile`] checks it
/// ([`check`](super::check), default options): what this writes, the
/// readers read back. A NaN would otherwise be written as `null` and lost.
/// [`write_pile_unchecked`] writes a pile as it is.
pub fn write_pile(pile: &Pile, w: impl Write) -> Result<(), PileError> {
    super::check(pile, &CheckOptions::default(), &FieldNames)?;
    write_pile_unchecked(pile, w)
}

/// [`write_pile`] without the check: for files the readers are meant to
/// refuse (tests of the readers). Non-finite floats are written as `null`.
pub fn write_pile_unchecked(pile: &Pile, mut w: impl Write) -> Result<(), PileError> {
    let j = |v: &dyn erased::Json| v.json();
    writeln!(w, "{{")?;
    writeln!(w, "  \"format\": \"{FORMAT}\",")?;
    writeln!(w, "  \"version\": {VERSION},")?;
    writeln!(w, "  \"isopile_version\": {},", j(&pile.isopile_version))?;
    writeln!(w, "  \"width\": {},", j(&pile.width))?;
    writeln!(w, "  \"law\": {},", j(&pile.law))?;
    writeln!(w, "  \"origin\": {},", j(&pile.origin))?;
    for (name, items, last) in [
        ("floor", &pile.floor[..], false),
        ("mobile", &pile.mobile[..], false),
    ] {
        write_array(&mut w, name, items.iter().map(|d| j(d)), last)?;
    }
    write_array(&mut w, "contacts", pile.contacts.iter().map(|c| j(c)), true)?;
    writeln!(w, "}}")?;
    Ok(())
}

fn write_array(
    w: &mut impl Write,
    name: &str,
    items: impl ExactSizeIterator<Item = String>,
    last: bool,
) -> std::io::Result<()> {
    let n = items.len();
    if n == 0 {
        writeln!(w, "  \"{name}\": []{}", if last { "" } else { "," })?;
        return Ok(());
    }
    writeln!(w, "  \"{name}\": [")?;
    for (k, s) in items.enumerate() {
        writeln!(w, "    {s}{}", if k + 1 < n { "," } else { "" })?;
    }
    writeln!(w, "  ]{}", if last { "" } else { "," })
}

mod erased {
    /// Serialize to compact JSON (the types here cannot fail to serialize).
    pub trait Json {
        fn json(&self) -> String;
    }
    impl<T: serde::Serialize> Json for T {
        fn json(&self) -> String {
            serde_json::to_string(self).expect("pile types always serialize")
        }
    }
}

/// Read and validate a pile document (version 1 or 2) with the default
/// [`CheckOptions`].
///
/// Checks, in order: that it is JSON with `"format": "isopile-pile"` and a
/// known `version`; that every field has the right type (serde reports line
/// and column); then everything [`check`](super::check) checks (numbers,
/// limits, the settle parameters, the floor, overlaps, the stored contacts
/// against the geometry; for version 1, the law against the scene). The
/// first problem is returned, naming the field and its value. A version-1
/// file and the version-2 file [`write_pile`] makes of it read as the same
/// [`Pile`].
pub fn read_pile(r: impl Read) -> Result<Pile, PileError> {
    read_pile_with(r, &CheckOptions::default()).map(|(p, _)| p)
}

/// [`read_pile`] with options, returning what [`check`](super::check)
/// measured too.
pub fn read_pile_with(
    mut r: impl Read,
    opts: &CheckOptions,
) -> Result<(Pile, PileReport), PileError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    read_pile_text(&text, opts).map(|(p, r, _)| (p, r))
}

/// `text` as a `T`, a failure named by the path of its field
/// ([`PileError::Field`]); syntax errors outside any field, and
/// trailing text, are [`PileError::Parse`].
fn parse<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, PileError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let source = e.into_inner();
        if path == "." {
            return PileError::Parse(source);
        }
        // the error's line and column point at the bad token
        let line = text
            .lines()
            .nth(source.line().saturating_sub(1))
            .unwrap_or("");
        let col = source.column().saturating_sub(1).min(line.len());
        let (before, at) = line.split_at_checked(col).unwrap_or((line, ""));
        if ["NaN", "Infinity", "-Infinity"]
            .iter()
            .any(|t| at.starts_with(t))
        {
            // NOTE: fields read through a buffer (flattened ones) lose their
            // path below the buffer; the key just before the token names it
            let key = before
                .rsplit_once(':')
                .and_then(|(k, _)| k.trim_end().strip_suffix('"'))
                .and_then(|k| k.rsplit_once('"'))
                .map(|(_, k)| k);
            let path = match key {
                Some(k) if !path.ends_with(k) => format!("{path}` at key `{k}"),
                _ => path,
            };
            return PileError::Field {
                path,
                source,
                hint: " (NaN and Infinity are not JSON numbers; Python's json.dump writes them \
                       unless allow_nan=False: the value is not finite)",
            };
        }
        PileError::Field {
            path,
            source,
            hint: "",
        }
    })?;
    de.end()?;
    Ok(value)
}

/// [`read_pile_with`] on the text of a file, returning the file's version
/// too.
pub(crate) fn read_pile_text(
    text: &str,
    opts: &CheckOptions,
) -> Result<(Pile, PileReport, u32), PileError> {
    let header: Header = parse(text)?;
    match &header.format {
        Some(serde_json::Value::String(s)) if s == FORMAT => {}
        Some(v) => {
            return Err(PileError::Format {
                found: v.to_string(),
            });
        }
        None => {
            return Err(PileError::Format {
                found: "nothing (field missing)".into(),
            });
        }
    }
    let version = match &header.version {
        Some(v) => match v.as_u64() {
            Some(k @ 1..=2) => k as u32,
            _ => {
                return Err(PileError::Version {
                    found: v.to_string(),
                });
            }
        },
        None => {
            return Err(PileError::Version {
                found: "nothing (field missing)".into(),
            });
        }
    };
    let (mut pile, recipe) = if version == 1 {
        let doc: PileDocV1 = parse(text)?;
        let (pile, recipe) = doc.into_pile();
        (pile, Some(recipe))
    } else {
        let doc: PileDoc = parse(text)?;
        let pile = Pile {
            width: doc.width,
            floor: doc.floor,
            mobile: doc.mobile,
            contacts: doc.contacts,
            law: doc.law,
            origin: doc.origin,
            isopile_version: doc.isopile_version,
        };
        (pile, None)
    };
    let mut report = check_versioned(&pile, opts, &FieldNames, recipe.as_ref())?;
    pile.contacts = std::mem::take(&mut report.contacts);
    Ok((pile, report, version))
}

#[derive(Serialize)]
struct DiskRow<'a> {
    id: usize,
    kind: &'a str,
    index: usize,
    x: Real,
    y: Real,
    radius: Real,
    mass: Real,
}

#[derive(Serialize)]
struct ContactRow<'a> {
    i: u32,
    j: u32,
    j_kind: &'a str,
    image: i32,
    delta: Real,
    s: Real,
    f_n: Real,
    f_t: Real,
}

/// Write the pile as two CSV tables for pandas users.
///
/// `disks`: `id, kind, index, x, y, radius, mass`, mobile disks first
/// (`id = index`), then floor disks (`id = N + index`). `contacts`:
/// `i, j, j_kind, image, delta, s, f_n, f_t` with the static forces
/// $f_n = k_n \delta$ and $f_t = -k_t s$ (m0 g).
pub fn write_csv(pile: &Pile, disks: impl Write, contacts: impl Write) -> Result<(), PileError> {
    let to_io = |e: csv::Error| PileError::Io(std::io::Error::other(e));
    let mut w = csv::Writer::from_writer(disks);
    let n = pile.mobile.len();
    for (kind, list, offset) in [("mobile", &pile.mobile, 0), ("floor", &pile.floor, n)] {
        for (k, d) in list.iter().enumerate() {
            w.serialize(DiskRow {
                id: offset + k,
                kind,
                index: k,
                x: d.x,
                y: d.y,
                radius: d.radius,
                mass: d.mass,
            })
            .map_err(to_io)?;
        }
    }
    w.flush()?;
    let mut w = csv::Writer::from_writer(contacts);
    for c in &pile.contacts {
        w.serialize(ContactRow {
            i: c.i,
            j: c.j,
            j_kind: if c.floor { "floor" } else { "mobile" },
            image: c.image,
            delta: c.delta,
            s: c.s,
            f_n: pile.law.k_n * c.delta,
            f_t: -pile.law.k_t * c.s,
        })
        .map_err(to_io)?;
    }
    w.flush()?;
    Ok(())
}
