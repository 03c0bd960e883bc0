use std::io::{Read, Write};

use serde::{Deserialize, Serialize};

use super::check::{CheckOptions, FieldNames, PileError, PileReport, check};
use super::scene::Scene;
use super::types::{Contact, Disk, Pile, RunInfo};
use crate::law::ContactLaw;
use crate::math::Real;

/// The `format` tag of a pile file.
pub const FORMAT: &str = "isopile-pile";
/// The pile-file version this build reads and writes.
pub const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PileDoc {
    format: String,
    version: u32,
    isopile_version: String,
    width: Real,
    scene: Scene,
    law: ContactLaw,
    run: RunInfo,
    floor: Vec<Disk>,
    mobile: Vec<Disk>,
    contacts: Vec<Contact>,
}

#[derive(Deserialize)]
struct Header {
    format: Option<serde_json::Value>,
    version: Option<serde_json::Value>,
}

/// Write a pile as a version-1 JSON document, one disk or contact per line.
///
/// Floats are written in their shortest round-trip form, so
/// [`read_pile`] gives back exactly the same numbers, and the same pile
/// always gives the same bytes.
pub fn write_pile(pile: &Pile, mut w: impl Write) -> Result<(), PileError> {
    let j = |v: &dyn erased::Json| v.json();
    writeln!(w, "{{")?;
    writeln!(w, "  \"format\": \"{FORMAT}\",")?;
    writeln!(w, "  \"version\": {VERSION},")?;
    writeln!(w, "  \"isopile_version\": {},", j(&pile.isopile_version))?;
    writeln!(w, "  \"width\": {},", j(&pile.width))?;
    writeln!(w, "  \"scene\": {},", j(&pile.scene))?;
    writeln!(w, "  \"law\": {},", j(&pile.law))?;
    writeln!(w, "  \"run\": {},", j(&pile.run))?;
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

/// Read and validate a pile document with the default [`CheckOptions`].
///
/// Checks, in order: that it is JSON with `"format": "isopile-pile"` and a
/// known `version`; that every field has the right type (serde reports line
/// and column); then everything [`check`] checks (numbers, limits, the
/// law against the scene, the floor, overlaps, the stored contacts against
/// the geometry). The first problem is returned, naming the field and its
/// value.
pub fn read_pile(r: impl Read) -> Result<Pile, PileError> {
    read_pile_with(r, &CheckOptions::default()).map(|(p, _)| p)
}

/// [`read_pile`] with options, returning what [`check`] measured too.
pub fn read_pile_with(
    mut r: impl Read,
    opts: &CheckOptions,
) -> Result<(Pile, PileReport), PileError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    let header: Header = serde_json::from_str(&text)?;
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
    match &header.version {
        Some(v) if v.as_u64() == Some(VERSION as u64) => {}
        Some(v) => {
            return Err(PileError::Version {
                found: v.to_string(),
            });
        }
        None => {
            return Err(PileError::Version {
                found: "nothing (field missing)".into(),
            });
        }
    }
    let doc: PileDoc = serde_json::from_str(&text)?;
    let pile = Pile {
        width: doc.width,
        floor: doc.floor,
        mobile: doc.mobile,
        contacts: doc.contacts,
        scene: doc.scene,
        law: doc.law,
        run: doc.run,
        isopile_version: doc.isopile_version,
    };
    let mut pile = pile;
    let mut report = check(&pile, opts, &FieldNames)?;
    pile.contacts = std::mem::take(&mut report.contacts);
    Ok((pile, report))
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
