//! The dependency rule of the crate: a module uses only the modules to its
//! left in the pipeline, so the data flow stays one way.

const ORDER: [&str; 17] = [
    "inputs",
    "math",
    "matrix_market",
    "geometry",
    "law",
    "pile",
    "dem",
    "network",
    "stiffness",
    "solve",
    "form",
    "response",
    "modes",
    "count",
    "report",
    "draw",
    "study",
];

fn files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn modules_use_only_the_modules_to_their_left() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut checked = 0;
    for (k, module) in ORDER.iter().enumerate() {
        let mut fs = Vec::new();
        let dir = src.join(module);
        if dir.is_dir() {
            files(&dir, &mut fs);
        } else {
            fs.push(src.join(format!("{module}.rs")));
        }
        for f in fs {
            // code only: doc comments may link anywhere
            let text: String = std::fs::read_to_string(&f)
                .unwrap()
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect::<Vec<_>>()
                .join("\n");
            for other in &ORDER[k + 1..] {
                for pat in [
                    format!("crate::{other}::"),
                    format!("crate::{other}}}"),
                    format!("crate::{other};"),
                    format!("crate::{other},"),
                ] {
                    assert!(
                        !text.contains(&pat),
                        "{} uses `{pat}`: {module} may only use modules left of it in {ORDER:?}",
                        f.display()
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 20, "found only {checked} files");
    // nothing in the library imports the CLI
    let mut all = Vec::new();
    files(&src, &mut all);
    for f in all
        .iter()
        .filter(|f| !f.starts_with(src.join("cli")) && !f.ends_with("main.rs"))
    {
        assert!(
            !std::fs::read_to_string(f).unwrap().contains("crate::cli"),
            "{} imports the CLI",
            f.display()
        );
    }
}

/// The CLI calls the stage facades (`pile`, `dem`, `form`, `response`,
/// `count`, `modes`, `report`, `draw`, `study`), never the inner stages:
/// what it needs from them is named by a facade, so the CLI stays parse,
/// one library call, print.
#[test]
fn the_cli_uses_only_the_stage_facades() {
    const INNER: [&str; 5] = ["stiffness", "solve", "network", "law", "geometry"];
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let mut fs = Vec::new();
    files(&dir, &mut fs);
    assert!(fs.len() > 10, "found only {} files in src/cli", fs.len());
    for f in fs {
        let text: String = std::fs::read_to_string(&f)
            .unwrap()
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        for inner in INNER {
            let pat = format!("isopile::{inner}");
            assert!(
                !text.contains(&pat),
                "{} uses `{pat}`: the CLI calls the stage facades; name what it needs in one",
                f.display()
            );
        }
    }
}

/// The library reports typed errors (`report::WriteError`, `draw::DrawError`,
/// `study::StudyError`, the stages' own): anyhow, which erases the type, is
/// for the CLI alone.
#[test]
fn only_the_cli_uses_anyhow() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let lib: Vec<_> = all
        .iter()
        .filter(|f| !f.starts_with(src.join("cli")) && !f.ends_with("main.rs"))
        .collect();
    assert!(lib.len() > 20, "found only {} library files", lib.len());
    for f in lib {
        assert!(
            !std::fs::read_to_string(f).unwrap().contains("anyhow"),
            "{} mentions anyhow: library code returns typed errors",
            f.display()
        );
    }
}
