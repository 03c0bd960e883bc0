//! `isopile draw` (issue 16): every kind of picture drawn on small settled
//! piles, as SVG and PNG, checked against the library's own counts: one
//! `<polyline>` per contact segment (twice for a contact across the
//! periodic boundary) and per hatched rattler, one per arrow, the image of
//! the requested size; bad input refused with a clear message and no file;
//! the study report's Fig. 5 laid out by the same code.

use std::path::Path;

use isopile::count::{CountParams, NumericPolicy, Tangential, count};
use isopile::draw::{DrawParams, What, class, draw, push_site};
use isopile::law::Friction;
use isopile::math::wrap_x;
use isopile::modes::{ModesParams, soft_modes};
use isopile::network::{ContactNetwork, NetContact, RattlerRule};
use isopile::pile::{Pile, write_pile};
use isopile::response::{ResponseParams, Site, center_site, push_floor_disk};
use isopile::study::report::arrows::{ArrowFigure, ArrowPanel};

use crate::util::*;

fn write_pile_file(d: &Dir, name: &str, pile: &Pile) -> String {
    let mut buf = Vec::new();
    write_pile(pile, &mut buf).unwrap();
    d.write(name, std::str::from_utf8(&buf).unwrap());
    name.to_string()
}

fn network(p: &Pile, frictional: bool) -> ContactNetwork {
    let rule = if frictional {
        RattlerRule::Frictional
    } else {
        RattlerRule::Frictionless
    };
    ContactNetwork::from_pile(p, rule).unwrap()
}

/// Times a contact is drawn in a view starting at x = 0: once, and once
/// more if its segment (centre of i to the touching image of j) leaves
/// $[0, L]$.
fn times_drawn(p: &Pile, c: &NetContact) -> usize {
    let x = wrap_x(p.mobile[c.i as usize].x, p.width);
    let end = x - (c.geom.n * c.geom.l).x;
    1 + usize::from(!(0.0..=p.width).contains(&end))
}

/// Times a disk is drawn: once, and once more if it overhangs the strip.
fn disk_times_drawn(p: &Pile, i: usize) -> usize {
    let d = &p.mobile[i];
    let x = wrap_x(d.x, p.width);
    1 + usize::from(x - d.radius < 0.0 || x + d.radius > p.width)
}

/// Width and height of an SVG document, from its root element.
fn svg_size(svg: &str) -> (u32, u32) {
    let head = &svg[svg.find("<svg").expect("an <svg> element")..];
    let head = &head[..head.find('>').unwrap()];
    let attr = |name: &str| -> u32 {
        let at = head.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        head[at..].split('"').next().unwrap().parse().unwrap()
    };
    (attr("width"), attr("height"))
}

/// Width and height of a PNG file, from its signature and IHDR chunk,
/// after decoding it whole (checksums, compressed data) and checking that
/// it is not blank: at least 1 % of its pixels dark.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    assert_eq!(&b[b.len() - 8..b.len() - 4], b"IEND", "a whole PNG");
    let be = |k: usize| u32::from_be_bytes(b[k..k + 4].try_into().unwrap());
    let mut dec = png::Decoder::new(std::io::Cursor::new(&b));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    assert_eq!((frame.width, frame.height), (be(16), be(20)));
    assert_eq!(frame.color_type, png::ColorType::Rgb);
    let dark = buf[..frame.buffer_size()]
        .chunks_exact(3)
        .filter(|p| p.iter().all(|&c| c < 128))
        .count();
    assert!(
        dark * 100 >= (frame.width * frame.height) as usize,
        "{}: {dark} dark pixels",
        path.display()
    );
    (frame.width, frame.height)
}

fn count_of(svg: &str, element: &str) -> usize {
    svg.matches(&format!("<{element} ")).count()
}

/// Draw `what` of pile file `f` as SVG and PNG at `width` px; check both
/// are of that width and the same height; return the SVG.
fn draw_both(d: &Dir, f: &str, what: &str, extra: &[&str], width: u32) -> String {
    let w = width.to_string();
    let mut svg = String::new();
    let mut heights = Vec::new();
    for ext in ["svg", "png"] {
        let out = format!("{what}.{ext}");
        let mut args = vec!["draw", f, "--what", what, "-o", &out, "--width-px", &w];
        args.extend_from_slice(extra);
        let o = d.run(&args);
        assert!(o.status.success(), "draw {what}: {}", stderr(&o));
        let s = stdout(&o);
        assert!(s.contains(&format!("picture     {out}")), "{s}");
        let size = if ext == "svg" {
            svg = std::fs::read_to_string(d.join(&out)).unwrap();
            assert!(svg.trim_end().ends_with("</svg>"), "a whole SVG");
            svg_size(&svg)
        } else {
            png_size(&d.join(&out))
        };
        assert_eq!(size.0, width, "{what}.{ext} is {width} px wide");
        assert!(size.1 > 50, "{what}.{ext} has a height: {size:?}");
        assert!(
            s.contains(&format!("{} x {} px", size.0, size.1)),
            "the size printed is the file's: {s}"
        );
        heights.push(size.1);
    }
    assert_eq!(heights[0], heights[1], "{what}: SVG and PNG of one drawing");
    svg
}

#[test]
fn forces_rattlers_clusters_and_zeta_draw_one_segment_per_contact() {
    let d = Dir::new("draw-contacts");
    let (fl, fr) = settled();
    // the frictional pile also counted without tangential springs, where
    // most of its disks are rattlers and its clusters small
    let off: &[&str] = &["--tangential", "off"];
    for (pile, name, frictional, extra) in [
        (fl, "fl.json", false, &[][..]),
        (fr, "fr.json", true, &[][..]),
        (fr, "fr.json", false, off),
    ] {
        let f = write_pile_file(&d, name, pile);
        let net = network(pile, frictional);
        assert!(
            net.contacts.len() > 60,
            "{name}: a settled pile has contacts"
        );
        let all: usize = net.contacts.iter().map(|c| times_drawn(pile, c)).sum();
        let copies = all - net.contacts.len();
        eprintln!(
            "{name}: {} contacts, {copies} across the periodic boundary",
            net.contacts.len()
        );
        assert!(copies > 0, "{name}: some contacts cross the boundary");

        // forces: every contact, width ~ f_n; nothing hatched, no arrows
        let svg = draw_both(&d, &f, "forces", extra, 500);
        assert_eq!(count_of(&svg, "polyline"), all, "{name} forces");
        let o = d.run(&["draw", &f, "-o", "again.svg", "--width-px", "500"]);
        let s = stdout(&o);
        assert!(
            s.contains(&format!(
                "{} contact segments (+{copies} copies across the periodic boundary), 0 arrows",
                net.contacts.len()
            )),
            "{s}"
        );
        // the default kind is forces
        let again = std::fs::read_to_string(d.join("again.svg")).unwrap();
        assert_eq!(count_of(&again, "polyline"), all);
        // every mobile disk drawn (its outline), and the floor
        let disks: usize = (0..pile.mobile.len())
            .map(|i| disk_times_drawn(pile, i))
            .sum();
        assert!(count_of(&svg, "circle") >= disks + pile.floor.len());

        // rattlers: every contact thin, one hatching per rattler drawn
        let hatched: usize = (0..pile.mobile.len())
            .filter(|&i| net.rattler[i])
            .map(|i| disk_times_drawn(pile, i))
            .sum();
        let svg = draw_both(&d, &f, "rattlers", extra, 333);
        if extra == off {
            assert!(
                hatched > 30,
                "{name} {extra:?}: rattlers to hatch ({hatched})"
            );
        }
        assert_eq!(count_of(&svg, "polyline"), all + hatched, "{name} rattlers");

        // clusters: the contacts between held disks, rattlers hatched
        let cp = CountParams {
            tangential: if frictional {
                Tangential::On
            } else {
                Tangential::Off
            },
            numeric: NumericPolicy::Never,
            ..CountParams::default()
        };
        let report = count(pile, &cp).unwrap();
        let active: usize = net.active_contacts().map(|c| times_drawn(pile, c)).sum();
        let unclustered: usize = (0..pile.mobile.len())
            .filter(|&i| report.clusters.cluster_of[i].is_none())
            .map(|i| disk_times_drawn(pile, i))
            .sum();
        let svg = draw_both(&d, &f, "clusters", extra, 640);
        assert_eq!(
            count_of(&svg, "polyline"),
            active + unclustered,
            "{name} clusters"
        );
        // one legend swatch per coloured cluster (up to 8, then "smaller")
        // (besides the background, the two masks beside the strip and the
        // two boundary lines)
        assert_eq!(
            count_of(&svg, "rect"),
            5 + report.clusters.count().min(9),
            "{name} cluster swatches"
        );
        if extra == off {
            assert!(
                report.clusters.count() > 1,
                "{name} {extra:?}: several clusters"
            );
        }

        // zeta: frictional piles only (the springs of the pile, whatever
        // the model)
        if pile.law.friction == Friction::Frictional {
            let svg = draw_both(&d, &f, "zeta", extra, 500);
            assert_eq!(count_of(&svg, "polyline"), all, "{name} zeta");
        } else {
            let o = d.run(&["draw", &f, "--what", "zeta", "-o", "z.svg"]);
            assert_error(&o, &[name, "needs a frictional pile"]);
            assert!(!d.join("z.svg").exists());
        }
    }
}

#[test]
fn response_and_mode_draw_one_arrow_per_moving_disk() {
    let d = Dir::new("draw-arrows");
    let (fl, fr) = settled();
    for (pile, name) in [(fl, "fl.json"), (fr, "fr.json")] {
        let f = write_pile_file(&d, name, pile);
        // two floor disks a mobile disk touches (an untouched one moves
        // nothing, see below)
        let touched: Vec<u32> = (0..pile.floor.len() as u32)
            .filter(|&k| pile.contacts.iter().any(|c| c.floor && c.j == k))
            .collect();
        assert!(touched.len() >= 2, "{name}: {touched:?}");
        for site in [touched[0], touched[touched.len() - 1]] {
            let r = push_floor_disk(
                pile,
                &ResponseParams {
                    site: Site::Index(site),
                    ..Default::default()
                },
            )
            .unwrap();
            let classes = r.d[0]
                .iter()
                .filter(|v| class(v[0].hypot(v[1])).is_some())
                .count();
            let continuous = r.d[0].iter().filter(|v| v[0].hypot(v[1]) >= 0.01).count();
            assert!(classes > 0, "{name} site {site}: the push moves disks");
            let s = site.to_string();
            let svg = draw_both(&d, &f, "response", &["--site", &s], 500);
            // one shaft per arrow; no contacts drawn
            assert_eq!(count_of(&svg, "polyline"), classes, "{name} site {site}");
            // heads: the arrows', the pushed disk's mark, and in the legend
            // three class arrows and the pushed mark
            assert_eq!(count_of(&svg, "polygon"), classes + 1 + 3 + 1);
            let svg = draw_both(
                &d,
                &f,
                "response",
                &["--site", &s, "--scale", "continuous"],
                500,
            );
            assert_eq!(count_of(&svg, "polyline"), continuous);
            assert_eq!(count_of(&svg, "polygon"), continuous + 1 + 1);
        }

        // --site center pushes the centre floor disk, or the nearest one
        // touched (as Fig. 5 does)
        let o = d.run(&["draw", &f, "--what", "response", "-o", "c.svg"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let k = push_site(pile).unwrap();
        assert!(
            stdout(&o).contains(&format!("unit push of floor disk {k} ")),
            "{}",
            stdout(&o)
        );
        if k != center_site(pile) {
            assert!(stderr(&o).contains("touches no mobile disk"));
        }
        // an untouched floor disk: a picture without arrows, and a warning
        if let Some(k) = (0..pile.floor.len() as u32).find(|k| !touched.contains(k)) {
            let s = k.to_string();
            let o = d.run(&[
                "draw", &f, "--what", "response", "--site", &s, "-o", "u.svg",
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            assert!(
                stderr(&o).contains("its push moves nothing"),
                "{}",
                stderr(&o)
            );
            let svg = std::fs::read_to_string(d.join("u.svg")).unwrap();
            assert_eq!(count_of(&svg, "polyline"), 0);
        }

        let m = soft_modes(
            pile,
            &ModesParams {
                count: 3,
                ..Default::default()
            },
        )
        .unwrap();
        let v = &m.modes[2].shape;
        let vmax = v.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
        let moving = v.iter().filter(|v| v[0].hypot(v[1]) >= 0.03 * vmax).count();
        assert!(moving > 0);
        let svg = draw_both(&d, &f, "mode", &["--mode", "2"], 500);
        assert_eq!(count_of(&svg, "polyline"), moving, "{name} mode 2");
        assert_eq!(count_of(&svg, "polygon"), moving + 1);
    }
}

#[test]
fn every_picture_has_a_title_line_and_a_legend() {
    let (_, fr) = settled();
    for what in [
        What::Forces,
        What::Response,
        What::Rattlers,
        What::Clusters,
        What::Zeta,
        What::Mode,
    ] {
        let params = DrawParams {
            what,
            label: "p.json".into(),
            site: Site::Index(3),
            ..DrawParams::default()
        };
        let drawing = draw(fr, &params).unwrap();
        let caption = &drawing.picture.panels[0].caption;
        let title = &caption[0];
        for key in [
            "p.json",
            "N = 60",
            "L = 8",
            "k_n = 1e3",
            fr.procedure().as_str(),
            "z = ",
        ] {
            assert!(title.contains(key), "{what:?}: title {title:?} lacks {key}");
        }
        assert_eq!(caption[1], drawing.summary.description);
        assert!(!drawing.picture.legend.is_empty(), "{what:?}: a legend");
        let svg = isopile::draw::render_svg(&drawing.picture).unwrap();
        assert!(svg.contains("N = 60"), "{what:?}: the title is drawn");
    }
}

#[test]
fn bad_input_gives_clear_errors_and_no_picture() {
    let d = Dir::new("draw-bad");
    let o = d.run(&["draw", "missing.json", "-o", "a.png"]);
    assert_error(&o, &["missing.json"]);
    d.write("junk.json", "{ not json");
    let o = d.run(&["draw", "junk.json", "-o", "a.png"]);
    assert_error(&o, &["junk.json", "not a valid pile document"]);
    let (fl, _) = settled();
    let f = write_pile_file(&d, "p.json", fl);
    let o = d.run(&[
        "draw", &f, "--what", "response", "--site", "8", "-o", "a.png",
    ]);
    assert_error(
        &o,
        &["push site 8 is out of range", "8 floor disks", "p.json"],
    );
    let o = d.run(&["draw", &f, "--site", "8", "-o", "a.png"]);
    assert_error(&o, &["push site 8 is out of range"]);
    let o = d.run(&["draw", &f, "--what", "response", "--site", "all"]);
    assert_error(&o, &["one push site"]);
    let o = d.run(&["draw", &f, "--what", "mode", "--mode", "500", "-o", "a.png"]);
    assert_error(&o, &["--mode 500", "mode(s)"]);
    let o = d.run(&["draw", &f, "-o", "a.jpg"]);
    assert_error(&o, &["a.jpg", "name the file .png or .svg"]);
    let o = d.run(&["draw", &f, "-o", "nowhere/a.png"]);
    assert_error(&o, &["nowhere", "does not exist"]);
    std::fs::create_dir(d.join("dir.png")).unwrap();
    let o = d.run(&["draw", &f, "-o", "dir.png"]);
    assert_error(&o, &["dir.png", "is a directory"]);
    // usage errors keep clap's exit code, 2, and name the choices
    let o = d.run(&["draw", &f, "--what", "stress"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("forces") && stderr(&o).contains("clusters"));
    let o = d.run(&["draw", &f, "--width-px", "3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        d.files(),
        vec!["dir.png", "junk.json", "p.json"],
        "no picture and no temporary file after errors"
    );
    // a disk in the air: drawn, but it has no response, count or modes;
    // each error said once
    d.write(
        "air.csv",
        "# width=3\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n1.0,3.86,0.5,0\n",
    );
    let o = d.run(&["draw", "air.csv", "-o", "air.svg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no contacts"), "{}", stderr(&o));
    std::fs::remove_file(d.join("air.svg")).unwrap();
    for (what, needle) in [
        ("response", "no degrees of freedom"),
        ("clusters", "no mobile degree of freedom"),
        ("mode", "no degrees of freedom"),
    ] {
        let o = d.run(&["draw", "air.csv", "--what", what, "-o", "air.svg"]);
        assert_error(&o, &["air.csv", needle]);
        assert_eq!(stderr(&o).matches(needle).count(), 1, "{}", stderr(&o));
    }
    std::fs::remove_file(d.join("air.csv")).unwrap();
    // the default output name: STEM-WHAT.png
    let o = d.run(&["draw", &f, "--width-px", "200"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&d.join("p-forces.png")).0, 200);
}

/// The study report's Fig. 5 and `isopile draw --what response` lay out
/// the same panel (disks, arrows, pushed disk) for the same pile and site.
#[test]
fn fig5_of_the_study_report_is_drawn_by_the_draw_code() {
    let d = Dir::new("draw-fig5");
    let (fl, _) = settled();
    let f = write_pile_file(&d, "p.json", fl);
    let (panel, solved) = ArrowPanel::from_file(&d.join(&f), "p".into()).unwrap();
    assert!(solved, "no field was recorded beside p.json");
    let site = panel.site;
    let fig = ArrowFigure {
        panels: vec![panel],
    };
    let fig5 = fig.picture();
    let drawing = draw(
        fl,
        &DrawParams {
            what: What::Response,
            site: Site::Index(site),
            ..DrawParams::default()
        },
    )
    .unwrap();
    let (a, b) = (&fig5.panels[0], &drawing.picture.panels[0]);
    assert!(!a.arrows.is_empty());
    assert_eq!(a.arrows, b.arrows);
    assert_eq!(a.mobile, b.mobile);
    assert_eq!(a.floor, b.floor);
    assert_eq!(a.pushed, b.pushed);
    assert_eq!(a.offset, b.offset);
    let svg = isopile::draw::render_svg(&fig).unwrap();
    assert_eq!(count_of(&svg, "polyline"), a.arrows.len());
}

/// A centre floor disk touched only by a rattler moves nothing when
/// pushed: `--site center` passes to the nearest floor disk that a disk
/// carrying load touches, says so, and draws its arrows; Fig. 5's fields
/// committed with the quick study push the site the rule picks.
#[test]
fn a_centre_touched_only_by_a_rattler_passes_to_a_loaded_site() {
    use isopile::law::{ContactLaw, Friction};
    use isopile::pile::{Disk, Recipe};
    let disk = |x: f64, y: f64, r: f64| Disk {
        x,
        y,
        radius: r,
        mass: 4.0 * r * r,
    };
    let (r, y) = (0.501, 0.866);
    // two disks in the pockets over floor disks 0-1 and 1-2, touching
    // each other (they carry load), and a disk touching floor disk 3
    // alone, off its top (it cannot carry its weight: a rattler); the
    // centre of the 8-wide strip is floor disk 3
    let recipe = Recipe {
        n: 3,
        width: 8,
        k_n: 1e3,
        friction: Friction::Frictionless,
        ..Recipe::default()
    };
    let pile = Pile {
        width: 8.0,
        floor: (0..8).map(|k| disk(k as f64 + 0.5, 0.0, 0.5)).collect(),
        mobile: vec![disk(1.0, y, r), disk(2.0, y, r), disk(3.2, 0.9, r)],
        contacts: Vec::new(),
        law: ContactLaw::frictionless(1e3),
        origin: hand_origin(&recipe, 0.0),
        isopile_version: "test".into(),
    };
    assert_eq!(center_site(&pile), 3);
    assert_eq!(network(&pile, false).rattler_ids(), vec![2]);
    assert_eq!(push_site(&pile), Some(2));
    let d = Dir::new("draw-rattler-centre");
    let f = write_pile_file(&d, "p.json", &pile);
    let o = d.run(&["draw", &f, "--what", "response", "-o", "c.svg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("or only rattlers"), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("unit push of floor disk 2 "),
        "{}",
        stdout(&o)
    );
    let svg = std::fs::read_to_string(d.join("c.svg")).unwrap();
    assert!(
        count_of(&svg, "polyline") > 0,
        "the push of site 2 moves disks"
    );

    // the committed Fig. 5 fields: the site the rule picks today
    let dir = data("results/quick/piles");
    let mut seen = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".fig5.json") else {
            continue;
        };
        let field: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let pile = isopile::pile::read_pile(
            std::fs::File::open(dir.join(format!("{stem}.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(
            Some(field["site"].as_u64().unwrap() as u32),
            push_site(&pile),
            "{name}"
        );
        seen += 1;
    }
    assert_eq!(seen, 8);
}

/// `-o -` is standard output, as for every command: the PNG goes there
/// and the printed summary moves to stderr.
#[test]
fn a_picture_to_standard_output_is_a_png() {
    let d = Dir::new("draw-stdout");
    let p = data("piles/structure-frictionless-kn1e4.json");
    let o = d.run(&["draw", p.to_str().unwrap(), "-o", "-", "--width-px", "200"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    // the IHDR width, big-endian at bytes 16..20
    assert_eq!(
        u32::from_be_bytes(o.stdout[16..20].try_into().unwrap()),
        200
    );
    assert!(
        stderr(&o).contains("picture     - (PNG, 200 x"),
        "{}",
        stderr(&o)
    );
}
