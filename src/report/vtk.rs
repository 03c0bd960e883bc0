use std::io::Write;

use crate::math::Real;
use crate::pile::Pile;

/// A per-mobile-disk vector field to attach to the disks (for example the
/// response $d_i$), with a name; floor disks get zero.
pub struct VtkField<'a> {
    /// Array name in ParaView.
    pub name: &'a str,
    /// One (x, y) per mobile disk.
    pub values: &'a [[Real; 2]],
}

/// Write `pile` as VTK XML PolyData (`.vtp`, ASCII).
///
/// Points: the mobile disks (ids 0..N), then the floor disks (N..N+L), then
/// one ghost point per contact through the periodic boundary (the partner's
/// image at $x_j + \mathrm{image}\,L$), so no contact line spans the box.
/// Cells: one vertex per disk (so ParaView draws them; glyph them by
/// `radius`), then one line per contact. Point data: `radius`, `mass`,
/// `floor` (0/1), `disk` (the disk id a point shows) and each field.
/// Cell data: `f_n` = $k_n\delta$ and `f_t` = $-k_t s$ (m0 g; 0 on vertices),
/// `delta`, `kind` (0 vertex, 1 mobile-mobile, 2 mobile-floor).
pub fn write_vtp(pile: &Pile, fields: &[VtkField<'_>], mut w: impl Write) -> std::io::Result<()> {
    let n = pile.mobile.len();
    let disks: Vec<&crate::pile::Disk> = pile.mobile.iter().chain(&pile.floor).collect();
    let nd = disks.len();
    // points: disks, then ghosts
    let mut points: Vec<(Real, Real, usize)> = disks
        .iter()
        .enumerate()
        .map(|(k, d)| (d.x, d.y, k))
        .collect();
    let mut lines = Vec::with_capacity(pile.contacts.len());
    for c in &pile.contacts {
        let j = if c.floor {
            n + c.j as usize
        } else {
            c.j as usize
        };
        let end = if c.image == 0 {
            j
        } else {
            points.push((disks[j].x + c.image as Real * pile.width, disks[j].y, j));
            points.len() - 1
        };
        lines.push((c.i as usize, end));
    }
    let np = points.len();
    let nl = lines.len();
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "<PolyData>")?;
    writeln!(
        w,
        "<Piece NumberOfPoints=\"{np}\" NumberOfVerts=\"{nd}\" NumberOfLines=\"{nl}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    )?;
    writeln!(w, "<Points>")?;
    array(
        &mut w,
        "Float64",
        "Points",
        3,
        points.iter().flat_map(|p| [p.0, p.1, 0.0]),
    )?;
    writeln!(w, "</Points>")?;
    writeln!(w, "<PointData Scalars=\"radius\">")?;
    array(
        &mut w,
        "Float64",
        "radius",
        1,
        points.iter().map(|p| disks[p.2].radius),
    )?;
    array(
        &mut w,
        "Float64",
        "mass",
        1,
        points.iter().map(|p| disks[p.2].mass),
    )?;
    array(
        &mut w,
        "Int32",
        "floor",
        1,
        points.iter().map(|p| (p.2 >= n) as i32),
    )?;
    array(
        &mut w,
        "Int64",
        "disk",
        1,
        points.iter().map(|p| p.2 as i64),
    )?;
    for f in fields {
        let v = |k: usize| if k < n { f.values[k] } else { [0.0, 0.0] };
        array(
            &mut w,
            "Float64",
            f.name,
            3,
            points.iter().flat_map(|p| [v(p.2)[0], v(p.2)[1], 0.0]),
        )?;
    }
    writeln!(w, "</PointData>")?;
    writeln!(w, "<CellData Scalars=\"f_n\">")?;
    let zeros = || std::iter::repeat_n(0.0, nd);
    let fn_ = pile.contacts.iter().map(|c| pile.law.k_n * c.delta);
    let ft = pile.contacts.iter().map(|c| -pile.law.k_t * c.s);
    let delta = pile.contacts.iter().map(|c| c.delta);
    array(&mut w, "Float64", "f_n", 1, zeros().chain(fn_))?;
    array(&mut w, "Float64", "f_t", 1, zeros().chain(ft))?;
    array(&mut w, "Float64", "delta", 1, zeros().chain(delta))?;
    let kind = pile.contacts.iter().map(|c| if c.floor { 2 } else { 1 });
    array(
        &mut w,
        "Int32",
        "kind",
        1,
        std::iter::repeat_n(0, nd).chain(kind),
    )?;
    writeln!(w, "</CellData>")?;
    writeln!(w, "<Verts>")?;
    array(&mut w, "Int64", "connectivity", 1, 0..nd as i64)?;
    array(&mut w, "Int64", "offsets", 1, 1..=nd as i64)?;
    writeln!(w, "</Verts>")?;
    writeln!(w, "<Lines>")?;
    array(
        &mut w,
        "Int64",
        "connectivity",
        1,
        lines.iter().flat_map(|&(a, b)| [a as i64, b as i64]),
    )?;
    array(
        &mut w,
        "Int64",
        "offsets",
        1,
        (1..=nl as i64).map(|k| 2 * k),
    )?;
    writeln!(w, "</Lines>")?;
    writeln!(w, "</Piece>")?;
    writeln!(w, "</PolyData>")?;
    writeln!(w, "</VTKFile>")?;
    Ok(())
}

fn array<T: std::fmt::Debug>(
    w: &mut impl Write,
    ty: &str,
    name: &str,
    components: usize,
    values: impl Iterator<Item = T>,
) -> std::io::Result<()> {
    write!(
        w,
        "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">"
    )?;
    for (k, v) in values.enumerate() {
        if k % (6 * components) == 0 {
            writeln!(w)?;
        } else {
            write!(w, " ")?;
        }
        write!(w, "{v:?}")?;
    }
    writeln!(w, "\n</DataArray>")
}
