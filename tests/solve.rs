//! `isopile solve` on Matrix Market files: the exported stiffness system
//! solved again gives the response of `respond`; reader round trip with the
//! writer; clear errors on bad files.

use faer::sparse::{SparseColMat, Triplet};
use isopile::matrix_market::{MatrixMarket, read_matrix_market};
use isopile::report::write_mtx;

use crate::util::*;

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_str(&stdout(o)).unwrap()
}

#[test]
fn the_exported_system_solves_to_the_response_of_respond() {
    let d = Dir::new("solve-export");
    for (pile, symmetric) in [
        ("piles/structure-frictionless-kn1e4.json", true),
        ("piles/response-frictional-kn1e3.json", false),
    ] {
        let p = data(pile);
        let p = p.to_str().unwrap();
        assert!(
            d.run(&["export", p, "--to", "mtx", "-o", "m"])
                .status
                .success()
        );
        let r = json(&d.run(&["respond", p, "--format", "json"]));
        let dofs = std::fs::read_to_string(d.join("m/dofs.csv")).unwrap();
        let is_uy: Vec<bool> = dofs.lines().skip(1).map(|l| l.ends_with(",u_y")).collect();
        for ordering in ["amd", "nd", "auto"] {
            let s = json(&d.run(&[
                "solve",
                "m/K_ff.mtx",
                "--rhs",
                "m/rhs.mtx",
                "--ordering",
                ordering,
                "--repeat",
                "2",
                "--format",
                "json",
                "-o",
                "x.mtx",
            ]));
            assert_eq!(s["symmetric"], symmetric, "{pile}");
            assert_eq!(s["n"].as_u64().unwrap() as usize, is_uy.len());
            assert!(s["relative_residual"].as_f64().unwrap() <= 1e-12, "{s}");
            for k in ["nnz_l", "ordering", "analyze_s", "factor_s", "solve_s"] {
                assert!(s.get(k).is_some(), "missing {k}");
            }
            let f = std::fs::File::open(d.join("x.mtx")).unwrap();
            let MatrixMarket::Dense(x) = read_matrix_market(std::io::BufReader::new(f)).unwrap()
            else {
                panic!("x.mtx is not an array file")
            };
            let d_y: f64 = x
                .values
                .iter()
                .zip(&is_uy)
                .filter(|(_, u)| **u)
                .map(|(v, _)| v.abs())
                .sum();
            let want = r["D_y"].as_f64().unwrap();
            assert!(
                (d_y - want).abs() <= 1e-9 * want,
                "{pile} {ordering}: {d_y} vs {want}"
            );
        }
    }
}

#[test]
fn the_reader_reads_what_the_writer_writes() {
    let t = vec![
        Triplet::new(0, 0, 4.0),
        Triplet::new(2, 0, -1.0 / 3.0),
        Triplet::new(1, 1, 1e-300),
        Triplet::new(0, 2, 7.5e12),
        Triplet::new(2, 2, -0.1),
    ];
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &t).unwrap();
    let mut buf = Vec::new();
    write_mtx(&a, "a comment\nover two lines", &mut buf).unwrap();
    let MatrixMarket::Sparse(m) = read_matrix_market(std::io::Cursor::new(buf)).unwrap() else {
        panic!()
    };
    let mut got = m.entries.clone();
    got.sort_by_key(|x| (x.1, x.0));
    let want: Vec<(usize, usize, f64)> = vec![
        (0, 0, 4.0),
        (2, 0, -1.0 / 3.0),
        (1, 1, 1e-300),
        (0, 2, 7.5e12),
        (2, 2, -0.1),
    ];
    assert_eq!(got, want, "bit-exact round trip");
}

#[test]
fn bad_matrices_get_clear_errors_and_no_output() {
    let d = Dir::new("solve-errors");
    let h = "%%MatrixMarket matrix coordinate real general\n";
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "nonsquare.mtx",
            format!("{h}2 3 2\n1 1 1\n2 2 1\n"),
            vec!["not square", "2 x 3"],
        ),
        (
            "trunc.mtx",
            format!("{h}2 2 3\n1 1 1\n2 2 1\n"),
            vec!["trunc.mtx", "declares 3", "has 2"],
        ),
        (
            "nan.mtx",
            format!("{h}2 2 2\n1 1 NaN\n2 2 1\n"),
            vec!["nan.mtx", "line 3", "NaN"],
        ),
        (
            "word.mtx",
            format!("{h}2 2 2\n1 1 one\n2 2 1\n"),
            vec!["line 3", "\"one\""],
        ),
        (
            "range.mtx",
            format!("{h}2 2 2\n1 1 1\n2 5 1\n"),
            vec!["line 4", "out of range"],
        ),
        (
            "emptycol.mtx",
            format!("{h}3 3 3\n1 1 1\n3 3 1\n1 3 1\n"),
            vec!["singular", "column 2"],
        ),
        (
            "singular.mtx",
            "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 1\n2 1 1\n2 2 1\n".into(),
            vec!["singular", "column"],
        ),
        (
            "huge.mtx",
            format!("{h}3000000000 3000000000 1\n1 1 1\n"),
            vec!["exceeds the limit"],
        ),
        (
            "notmm.mtx",
            "1 2 3\n".into(),
            vec!["not a Matrix Market file", "line 1"],
        ),
    ];
    for (name, text, needles) in cases {
        d.write(name, &text);
        let o = d.run(&["solve", name, "-o", "x.mtx"]);
        let mut all = needles.clone();
        all.push(name);
        assert_error(&o, &all);
        assert!(!d.join("x.mtx").exists(), "{name}: no output on error");
    }
    let o = d.run(&["solve", "missing.mtx"]);
    assert_error(&o, &["missing.mtx"]);
    let o = d.run(&["solve", "nan.mtx", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2));
    d.write("a.mtx", &format!("{h}2 2 2\n1 1 2\n2 2 4\n"));
    d.write(
        "b.mtx",
        "%%MatrixMarket matrix array real general\n3 1\n1\n2\n3\n",
    );
    let o = d.run(&["solve", "a.mtx", "--rhs", "b.mtx"]);
    assert_error(&o, &["b.mtx", "3 rows"]);
    let s = json(&d.run(&["solve", "a.mtx", "--format", "json"]));
    assert!(s["error_vs_ones"].as_f64().unwrap() < 1e-15);
}

/// The solution written by `solve -o`, as a vector.
fn solution(d: &Dir, name: &str) -> Vec<f64> {
    let f = std::fs::File::open(d.join(name)).unwrap();
    let MatrixMarket::Dense(x) = read_matrix_market(std::io::BufReader::new(f)).unwrap() else {
        panic!("{name} is not an array file")
    };
    x.values
}

#[test]
fn an_empty_matrix_is_refused_whatever_the_ordering() {
    let d = Dir::new("solve-empty");
    let h = "%%MatrixMarket matrix coordinate real general\n";
    d.write("zero.mtx", &format!("{h}0 0 0\n"));
    d.write("zero3.mtx", &format!("{h}0 3 0\n"));
    d.write(
        "zero_array.mtx",
        "%%MatrixMarket matrix array real general\n0 0\n",
    );
    for ordering in ["auto", "amd", "nd"] {
        let o = d.run(&["solve", "zero.mtx", "--ordering", ordering, "-o", "x.mtx"]);
        assert_error(&o, &["zero.mtx", "the matrix is empty (0 x 0)"]);
        assert!(!d.join("x.mtx").exists());
    }
    assert_error(
        &d.run(&["solve", "zero3.mtx", "--ordering", "nd"]),
        &["zero3.mtx", "the matrix is empty (0 x 3)"],
    );
    assert_error(
        &d.run(&["solve", "zero_array.mtx"]),
        &["zero_array.mtx", "the matrix is empty (0 x 0)"],
    );
}

#[cfg(unix)]
#[test]
fn endless_and_binary_inputs_are_refused_at_once() {
    let d = Dir::new("solve-endless");
    d.write(
        "a.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 2\n2 2 4\n",
    );
    let t = std::time::Instant::now();
    let o = d.run(&["solve", "/dev/zero"]);
    assert_error(
        &o,
        &[
            "/dev/zero",
            "binary data (a NUL byte at offset 0), not a text file",
        ],
    );
    let o = d.run(&["solve", "a.mtx", "--rhs", "/dev/zero"]);
    assert_error(&o, &["/dev/zero", "NUL byte at offset 0"]);
    assert!(t.elapsed().as_secs() < 20, "took {:?}", t.elapsed());
    // a first line of 3 MiB without a newline, and a NUL byte further on
    d.write("long.mtx", &"%".repeat(3 << 20));
    let o = d.run(&["solve", "long.mtx"]);
    assert_error(
        &o,
        &[
            "long.mtx",
            "line 1 is longer than 1 MiB: not a Matrix Market file",
        ],
    );
    d.write(
        "nul.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 2\0\n2 2 4\n",
    );
    assert_error(
        &d.run(&["solve", "nul.mtx"]),
        &["nul.mtx", "NUL byte at offset 57"],
    );
}

#[test]
fn no_output_replaces_an_input() {
    let d = Dir::new("solve-clobber");
    let a = "%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 2\n2 2 4\n";
    let b = "%%MatrixMarket matrix array real general\n2 1\n1\n2\n";
    d.write("a.mtx", a);
    d.write("b.mtx", b);
    let o = d.run(&["solve", "a.mtx", "-o", "a.mtx"]);
    assert_error(&o, &["a.mtx"]);
    let o = d.run(&["solve", "a.mtx", "--rhs", "b.mtx", "-o", "./b.mtx"]);
    assert_error(&o, &["b.mtx"]);
    assert_eq!(std::fs::read_to_string(d.join("a.mtx")).unwrap(), a);
    assert_eq!(std::fs::read_to_string(d.join("b.mtx")).unwrap(), b);
    // another file is written as before
    assert!(
        d.run(&["solve", "a.mtx", "--rhs", "b.mtx", "-o", "x.mtx"])
            .status
            .success()
    );
    assert_eq!(solution(&d, "x.mtx"), vec![0.5, 0.5]);
}

#[test]
fn symmetric_matrices_with_zero_diagonal_entries_are_solved() {
    let d = Dir::new("solve-kkt");
    let sym = "%%MatrixMarket matrix coordinate real symmetric\n";
    let general = "%%MatrixMarket matrix coordinate real general\n";
    let arr = "%%MatrixMarket matrix array real general\n";
    // (name, A, b, the exact x, factorization)
    let cases = [
        (
            // KKT [[2, 0, 1], [0, 2, 1], [1, 1, 0]], det -4: LDL^T works
            // (pivots 2, 2, -1)
            "kkt3.mtx",
            format!("{sym}3 3 5\n1 1 2\n2 2 2\n3 1 1\n3 2 1\n3 3 0\n"),
            format!("{arr}3 1\n5\n7\n3\n"),
            vec![1.0, 2.0, 3.0],
            "ldlt",
        ),
        (
            // [[I_4, c], [c^T, 0]], c = (1, 1, 1, 0): no diagonal entry
            // at (5, 5) at all
            "kkt5.mtx",
            format!("{sym}5 5 7\n1 1 1\n2 2 1\n3 3 1\n4 4 1\n5 1 1\n5 2 1\n5 3 1\n"),
            format!("{arr}5 1\n6\n7\n8\n4\n6\n"),
            vec![1.0, 2.0, 3.0, 4.0, 5.0],
            "ldlt",
        ),
        (
            // [[0, 1], [1, 0]]: unpivoted LDL^T breaks down, LU does not
            "perm.mtx",
            format!("{sym}2 2 1\n2 1 1\n"),
            format!("{arr}2 1\n2\n3\n"),
            vec![3.0, 2.0],
            "lu",
        ),
        (
            // the same with an explicit zero, general header
            "perm_gen.mtx",
            format!("{general}2 2 3\n1 1 0\n1 2 1\n2 1 1\n"),
            format!("{arr}2 1\n2\n3\n"),
            vec![3.0, 2.0],
            "lu",
        ),
        (
            // [[0, 1, 0], [1, 0, 1], [0, 1, 1]], det -1
            "kkt3b.mtx",
            format!("{sym}3 3 4\n1 1 0\n2 1 1\n3 2 1\n3 3 1\n"),
            format!("{arr}3 1\n2\n4\n5\n"),
            vec![1.0, 2.0, 3.0],
            "lu",
        ),
    ];
    for (name, a, b, want, factorization) in cases {
        d.write(name, &a);
        d.write("b.mtx", &b);
        for ordering in ["amd", "nd"] {
            let o = d.run(&[
                "solve",
                name,
                "--rhs",
                "b.mtx",
                "--ordering",
                ordering,
                "--format",
                "json",
                "-o",
                "x.mtx",
            ]);
            let s = json(&o);
            assert_eq!(s["factorization"], factorization, "{name}: {s}");
            assert_eq!(s["symmetric"], true, "{name}");
            if factorization == "lu" {
                let kind = s["kind"].as_str().unwrap();
                assert!(kind.contains("LDL^T had a zero pivot"), "{name}: {kind}");
                let why = s["ldlt_fallback"].as_str().unwrap();
                assert!(why.contains("zero pivot in column"), "{name}: {why}");
            } else {
                assert!(s["ldlt_fallback"].is_null(), "{name}: {s}");
            }
            let r = s["relative_residual"].as_f64().unwrap();
            assert!(r <= 1e-12, "{name}: residual {r}");
            let x = solution(&d, "x.mtx");
            assert_eq!(x.len(), want.len());
            for (got, w) in x.iter().zip(&want) {
                assert!((got - w).abs() <= 1e-12, "{name} {ordering}: {x:?}");
            }
        }
        // the table says so too
        let o = d.run(&["solve", name]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        if factorization == "lu" {
            assert!(
                stdout(&o).contains("lu (symmetric, faer LU; LDL^T had a zero pivot)"),
                "{}",
                stdout(&o)
            );
        }
    }
}

#[test]
fn singular_matrices_are_named_so_with_their_column() {
    let d = Dir::new("solve-singular");
    let general = "%%MatrixMarket matrix coordinate real general\n";
    let sym = "%%MatrixMarket matrix coordinate real symmetric\n";
    let cases = [
        // (1,1) = 1 and -1 listed: they cancel, column 1 is zero
        (
            "cancel.mtx",
            format!("{general}2 2 4\n1 1 1\n1 1 -1\n2 2 3\n1 2 1\n"),
            vec!["singular", "column 1"],
        ),
        // an explicit zero row
        (
            "zerorow.mtx",
            format!("{general}2 2 3\n1 1 1\n2 1 0\n1 2 1\n"),
            vec!["singular", "row 2"],
        ),
        // column 2 = 2 column 1, unsymmetric: LU has an exact zero pivot
        (
            "dependent.mtx",
            format!("{general}2 2 4\n1 1 1\n1 2 2\n2 1 3\n2 2 6\n"),
            vec!["singular", "zero pivot", "column 2"],
        ),
        // symmetric and singular: LDL^T and LU both have a zero pivot
        (
            "sym.mtx",
            format!("{sym}2 2 3\n1 1 1\n2 1 1\n2 2 1\n"),
            vec!["singular", "zero pivot", "column"],
        ),
        // a round-off zero pivot: [[0.1, 0.3], [0.3, 0.9]]
        (
            "roundoff.mtx",
            format!("{sym}2 2 3\n1 1 0.1\n2 1 0.3\n2 2 0.9\n"),
            vec!["singular", "zero pivot", "column"],
        ),
        // a free-free chain of springs: the rigid translation
        (
            "chain.mtx",
            format!("{sym}3 3 5\n1 1 1\n2 1 -1\n2 2 2\n3 2 -1\n3 3 1\n"),
            vec!["singular", "zero pivot", "column"],
        ),
    ];
    for (name, text, needles) in cases {
        d.write(name, &text);
        for ordering in ["amd", "nd"] {
            let o = d.run(&["solve", name, "--ordering", ordering, "-o", "x.mtx"]);
            let mut all = needles.clone();
            all.push(name);
            assert_error(&o, &all);
            // (`_inf` names a norm, not a value)
            let err = stderr(&o).replace("_inf", "");
            for wrong in ["NaN", "inf", "isopile count", "pile", "stiffness"] {
                assert!(!err.contains(wrong), "{name}: {err}");
            }
            assert!(!d.join("x.mtx").exists());
        }
    }
}

#[test]
fn a_directory_or_a_fraction_in_an_integer_file_gets_one_clear_error() {
    let d = Dir::new("solve-minor");
    std::fs::create_dir_all(d.join("somedir")).unwrap();
    let o = d.run(&["solve", "somedir"]);
    assert_error(&o, &["somedir", "is a directory"]);
    let err = stderr(&o);
    assert_eq!(
        err.to_lowercase().matches("is a directory").count(),
        1,
        "{err}"
    );
    d.write(
        "int.mtx",
        "%%MatrixMarket matrix coordinate integer general\n2 2 2\n1 1 4.5\n2 2 3\n",
    );
    assert_error(
        &d.run(&["solve", "int.mtx"]),
        &["int.mtx", "line 3", "integer", "\"4.5\""],
    );
}

#[test]
fn a_right_hand_side_with_no_columns_is_refused() {
    let d = Dir::new("solve-rhs0");
    d.write(
        "a.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 4\n2 2 3\n1 2 1\n",
    );
    d.write(
        "rhs0.mtx",
        "%%MatrixMarket matrix array real general\n2 0\n",
    );
    d.write(
        "rhs0c.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 0 0\n",
    );
    for rhs in ["rhs0.mtx", "rhs0c.mtx"] {
        let o = d.run(&["solve", "a.mtx", "--rhs", rhs, "-o", "x.mtx"]);
        assert_error(&o, &[rhs, "no columns"]);
        assert!(!d.join("x.mtx").exists());
    }
}

/// faer's LU reports a structurally singular matrix by the elimination
/// step that found no pivot; the error must name the column of K, which
/// differs from the step once the column order is not the identity.
#[test]
fn a_structurally_singular_unsymmetric_matrix_names_its_empty_column() {
    use isopile::solve::{Kind, SolveError, SolveParams, analyze, factorize};
    // 5 x 5, unsymmetric, column `empty` has no entry at all (and row
    // `empty` none either): LU cannot find a pivot for that column
    for empty in 0..5 {
        let mut t = Vec::new();
        for i in 0..5usize {
            if i == empty {
                continue;
            }
            t.push(Triplet::new(i, i, 4.0 + i as f64));
            for j in [(i + 1) % 5, (i + 3) % 5] {
                if j != empty {
                    t.push(Triplet::new(i, j, 1.0 + 0.1 * j as f64));
                }
            }
        }
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(5, 5, &t).unwrap();
        let a = analyze(k.as_ref(), Kind::Lu).unwrap();
        match factorize(&a, k.as_ref(), &SolveParams::default()) {
            Err(SolveError::Singular { first, .. }) => {
                assert_eq!(first, empty, "empty column {empty}")
            }
            Err(e) => panic!("empty column {empty}: {e}"),
            Ok(_) => panic!("empty column {empty}: factorized"),
        }
    }
}

/// `%%MatrixMarket coordinate real general` text of the entries
/// `(row, column, value)` (0-based) of an n x n matrix.
fn general_mtx(n: usize, entries: &[(usize, usize, f64)]) -> String {
    let mut s = format!(
        "%%MatrixMarket matrix coordinate real general\n{n} {n} {}\n",
        entries.len()
    );
    for &(i, j, v) in entries {
        s += &format!("{} {} {v:e}\n", i + 1, j + 1);
    }
    s
}

/// A block singular to working precision beside a block 1e9 times larger:
/// the residual of the whole is small, the solution of the small block has
/// no correct digit. The forward error bound sees it; the same matrix
/// without the singular block solves, with a bound near round-off.
#[test]
fn a_singular_block_hidden_beside_a_large_one_is_refused_by_the_error_bound() {
    let d = Dir::new("solve-hidden-singular");
    // 8 x 8 well-conditioned block (diagonally dominant, unsymmetric), x 1e9
    let mut big = Vec::new();
    for i in 0..8 {
        big.push((i, i, 4e9));
        big.push((i, (i + 1) % 8, 1e9));
        big.push(((i + 3) % 8, i, -0.5e9));
    }
    // det = c/3 - 0.3/7 ~ 1e-17: singular to working precision (cond ~ 1e16)
    let c = (0.3f64 * 3.0 / 7.0).next_up();
    let mut hidden = big.clone();
    hidden.extend([(8, 8, 1.0 / 3.0), (8, 9, 1.0 / 7.0), (9, 8, 0.3), (9, 9, c)]);
    d.write("hidden.mtx", &general_mtx(10, &hidden));
    let rhs = |n: usize| {
        let mut s = format!("%%MatrixMarket matrix array real general\n{n} 1\n");
        for i in 0..n {
            s += &format!(
                "{}\n",
                if i < 8 {
                    1e9 * (1.0 + i as f64)
                } else {
                    1.0 - 2.0 * (i - 8) as f64
                }
            );
        }
        s
    };
    d.write("b10.mtx", &rhs(10));
    for ordering in ["amd", "nd"] {
        let o = d.run(&[
            "solve",
            "hidden.mtx",
            "--rhs",
            "b10.mtx",
            "--ordering",
            ordering,
            "-o",
            "x.mtx",
        ]);
        assert_error(&o, &["hidden.mtx", "forward error bound", "no digit"]);
        assert!(!d.join("x.mtx").exists());
    }
    // the well-conditioned part alone: solved, and the bound says so
    let mut good = big;
    good.extend([(8, 8, 1.0), (9, 9, 2.0)]);
    d.write("good.mtx", &general_mtx(10, &good));
    let v = json(&d.run(&["solve", "good.mtx", "--rhs", "b10.mtx", "--format", "json"]));
    let bound = v["forward_error_bound"].as_f64().unwrap();
    assert!(bound > 0.0 && bound < 1e-12, "bound {bound}");
}

/// A `general` file is solved as symmetric only if every pair agrees to
/// round-off of its own size: one large entry elsewhere must not make 2
/// and 1.5 "equal" (LDL^T of one triangle would solve another matrix).
#[test]
fn a_large_entry_does_not_make_an_unsymmetric_matrix_symmetric() {
    let d = Dir::new("solve-near-symmetric");
    let a = general_mtx(
        3,
        &[
            (0, 0, 1e14),
            (1, 1, 1.0),
            (1, 2, 2.0),
            (2, 1, 1.5),
            (2, 2, 1.0),
        ],
    );
    d.write("a.mtx", &a);
    d.write(
        "b.mtx",
        "%%MatrixMarket matrix array real general\n3 1\n1e14\n1\n0\n",
    );
    let v = json(&d.run(&[
        "solve", "a.mtx", "--rhs", "b.mtx", "--format", "json", "-o", "x.mtx",
    ]));
    assert_eq!(v["symmetric"], false);
    // [[1, 2], [1.5, 1]] (x2, x3) = (1, 0): x2 = -1/2, x3 = 3/4
    let x = solution(&d, "x.mtx");
    for (got, want) in x.iter().zip([1.0, -0.5, 0.75]) {
        assert!((got - want).abs() < 1e-14, "{x:?}");
    }
    // and a symmetric one up to its round-off still is
    let s = general_mtx(
        2,
        &[
            (0, 0, 1e6),
            (0, 1, 0.3),
            (1, 0, 0.3 * (1.0 + 1e-15)),
            (1, 1, 2.0),
        ],
    );
    d.write("s.mtx", &s);
    assert_eq!(
        json(&d.run(&["solve", "s.mtx", "--format", "json"]))["symmetric"],
        true
    );
}

/// scipy's `mmwrite` writes a symmetric square array (every 1x1 array
/// among them) as `array real symmetric`: read as the full matrix.
#[test]
fn symmetric_arrays_as_scipy_writes_them_are_read() {
    let d = Dir::new("solve-symmetric-array");
    d.write(
        "a.mtx",
        "%%MatrixMarket matrix array real symmetric\n2 2\n4\n1\n3\n",
    );
    d.write(
        "b.mtx",
        "%%MatrixMarket matrix array real general\n2 1\n5\n4\n",
    );
    d.write(
        "one.mtx",
        "%%MatrixMarket matrix array real symmetric\n1 1\n2\n",
    );
    d.write(
        "one-a.mtx",
        "%%MatrixMarket matrix coordinate real general\n1 1 1\n1 1 4\n",
    );
    // [[4, 1], [1, 3]] x = (5, 4): x = (1, 1)
    let o = d.run(&["solve", "a.mtx", "--rhs", "b.mtx", "-o", "x.mtx"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for v in solution(&d, "x.mtx") {
        assert!((v - 1.0).abs() < 1e-15);
    }
    let o = d.run(&["solve", "one-a.mtx", "--rhs", "one.mtx", "-o", "y.mtx"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(solution(&d, "y.mtx"), vec![0.5]);
}

/// Rows and columns in very different units (D A D and D A with D from
/// 1e-12 to 1e12, A well conditioned) are equilibrated and solved to
/// round-off componentwise; numpy solves them too, and before the
/// equilibration the symmetric ones were called singular. A well-scaled
/// matrix (a frictional disk network's K, rotations beside translations)
/// is left as it is.
#[test]
fn badly_scaled_rows_and_columns_are_equilibrated_and_solved() {
    let d = Dir::new("solve-equilibrated");
    let n = 6;
    let a = |i: usize, j: usize| -> f64 {
        if i == j {
            8.0 + i as f64
        } else {
            1.0 / (1.0 + i as f64 + j as f64)
        }
    };
    let scales = [1.0, 1e-7, 1e7, 1e-12, 1e12, 3.0];
    // x_true = D^-1 z: the scaled problem (D A D) (D^-1 ... ) is well posed
    let z: Vec<f64> = (0..n).map(|i| 1.0 + 0.5 * i as f64).collect();
    for symmetric in [true, false] {
        let m = |i: usize, j: usize| {
            if symmetric {
                scales[i] * a(i, j) * scales[j]
            } else {
                scales[i] * (a(i, j) + 0.3 * (i as f64 - j as f64))
            }
        };
        let x_true: Vec<f64> = (0..n)
            .map(|j| if symmetric { z[j] / scales[j] } else { z[j] })
            .collect();
        let mut entries = Vec::new();
        for i in 0..n {
            for j in 0..n {
                entries.push((i, j, m(i, j)));
            }
        }
        let mut text = format!(
            "%%MatrixMarket matrix coordinate real general\n{n} {n} {}\n",
            entries.len()
        );
        for &(i, j, v) in &entries {
            text += &format!("{} {} {v:.17e}\n", i + 1, j + 1);
        }
        d.write("a.mtx", &text);
        let mut rhs = format!("%%MatrixMarket matrix array real general\n{n} 1\n");
        for i in 0..n {
            let b: f64 = (0..n).map(|j| m(i, j) * x_true[j]).sum();
            rhs += &format!("{b:.17e}\n");
        }
        d.write("b.mtx", &rhs);
        let v = json(&d.run(&[
            "solve", "a.mtx", "--rhs", "b.mtx", "--format", "json", "-o", "x.mtx",
        ]));
        assert_eq!(v["symmetric"], symmetric, "{v}");
        assert_eq!(v["equilibrated"], true, "{v}");
        let x = solution(&d, "x.mtx");
        for (i, (&xi, &ti)) in x.iter().zip(&x_true).enumerate() {
            assert!(
                ((xi - ti) / ti).abs() < 1e-12,
                "symmetric {symmetric}: x[{i}] = {xi:e}, true {ti:e}"
            );
        }
        let bound = v["forward_error_bound"].as_f64().unwrap();
        assert!(bound < 1e-10, "bound {bound}");
    }
    // a frictional pile's material K (k_t r^2 rows beside k_n rows): not
    // scaled
    let pile = data("piles/response-frictional-kn1e6.json")
        .display()
        .to_string();
    let o = d.run(&[
        "export",
        &pile,
        "--to",
        "mtx",
        "--prestress",
        "off",
        "-o",
        "sys",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&d.run(&["solve", "sys/K_ff.mtx", "--format", "json"]));
    assert_eq!(v["equilibrated"], false, "{v}");
}

fn array_mtx(v: &[f64]) -> String {
    let mut s = format!("%%MatrixMarket matrix array real general\n{} 1\n", v.len());
    for x in v {
        s += &format!("{x:.17e}\n");
    }
    s
}

/// Solves are judged by their backward error and their forward error
/// bound, not by the residual relative to b nor by a pivot below 1e-11 of
/// its column. `[[1, 1], [1, 1 + d]]` with d = 2^-42 has the exact inverse
/// `[[1 + d, -1], [-1, 1]] / d`, so for b = (1, 0) x = (2^42 + 1, -2^42)
/// (condition number 1.8e13, smallest pivot d); `[[1, p], [1, q]]` with
/// p = 1.0000000000002 and q = 1.0000000001 (audit 7) gives x = (q, -1) /
/// (q - p), with q - p exact (Sterbenz), and |b - A x| / |b| above 1e-8
/// for x rounded. Both are solved, the true error within the bound, which
/// is below 1.
#[test]
fn a_badly_conditioned_system_is_solved_within_its_error_bound() {
    let d = Dir::new("solve-illcond");
    let delta = 2f64.powi(-42);
    let (p, q) = (1.0000000000002f64, 1.0000000001f64);
    let cases = [
        (
            "sym.mtx",
            "symmetric",
            vec![(0, 0, 1.0), (1, 0, 1.0), (1, 1, 1.0 + delta)],
            [2f64.powi(42) + 1.0, -(2f64.powi(42))],
        ),
        (
            "gen.mtx",
            "general",
            vec![(0, 0, 1.0), (1, 0, 1.0), (0, 1, p), (1, 1, q)],
            [q / (q - p), -1.0 / (q - p)],
        ),
    ];
    d.write("b.mtx", &array_mtx(&[1.0, 0.0]));
    for (name, header, entries, exact) in cases {
        let mut text = format!(
            "%%MatrixMarket matrix coordinate real {header}\n2 2 {}\n",
            entries.len()
        );
        for (i, j, v) in entries {
            text += &format!("{} {} {v:.17e}\n", i + 1, j + 1);
        }
        d.write(name, &text);
        let v = json(&d.run(&[
            "solve", name, "--rhs", "b.mtx", "--format", "json", "-o", "x.mtx",
        ]));
        let x = solution(&d, "x.mtx");
        let err = (x[0] - exact[0]).abs().max((x[1] - exact[1]).abs()) / exact[0].abs();
        let bound = v["forward_error_bound"].as_f64().unwrap();
        assert!(
            err <= bound && bound < 1.0,
            "{name}: error {err:e}, bound {bound:e}"
        );
        assert!(v["backward_error"].as_f64().unwrap() < 1e-15, "{name}: {v}");
    }
}

/// Entries near both ends of the range of doubles: `D A D` with D from
/// 2^-500 to 2^500 (entries up to 2^1002, beyond where a product's
/// Dekker split overflows) and an exact solution (x = D^-1 y, b = D A y
/// with small integers A, y: every product exact); a 1x1 matrix of 2e300;
/// and `[[2e-155, 1e155], [1e-155, 3e155]]`, whose column scalings
/// (2^1029) are beyond the range of doubles, x = (4e154, 2e-156) by
/// Cramer's rule; the identity with b of 1.7e308 (|A||x| + |b| beyond
/// the range in the error bound); `[[1, 1], [1, -1]] 1e308`, whose LU
/// overflows unless it is scaled (as LAPACK's `dgesvx` scales a matrix
/// with entries beyond 2^969). All solved to round-off; `A 1` beyond the
/// range is refused as a default right-hand side.
#[test]
fn entries_near_the_ends_of_the_double_range_are_solved() {
    let d = Dir::new("solve-extreme");
    let n = 6;
    let e = [-500, 500, 0, -250, 250, 499];
    let s = |i: usize| 2f64.powi(e[i]);
    let a = |i: usize, j: usize| -> f64 {
        match (i as i64 - j as i64).abs() {
            0 => 4.0,
            1 => -1.0,
            _ => 0.0,
        }
    };
    let y: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
    let mut entries = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if a(i, j) != 0.0 {
                entries.push((i, j, s(i) * a(i, j) * s(j)));
            }
        }
    }
    d.write("dad.mtx", &general_mtx(n, &entries));
    let b: Vec<f64> = (0..n)
        .map(|i| s(i) * (0..n).map(|j| a(i, j) * y[j]).sum::<f64>())
        .collect();
    d.write("dad-b.mtx", &array_mtx(&b));
    let x_true: Vec<f64> = (0..n).map(|i| y[i] / s(i)).collect();
    let cases: [(&str, String, Vec<f64>, Vec<f64>); 5] = [
        ("dad.mtx", "dad-b.mtx".into(), b, x_true),
        (
            "eye.mtx",
            "huge.mtx".into(),
            vec![1.7e308, -1.7e308],
            vec![1.7e308, -1.7e308],
        ),
        (
            "top.mtx",
            "top-b.mtx".into(),
            vec![1e308, 0.0],
            vec![0.5, 0.5],
        ),
        ("big.mtx", "one.mtx".into(), vec![1.0], vec![1.0 / 2e300]),
        (
            "cols.mtx",
            "ones.mtx".into(),
            vec![1.0, 1.0],
            vec![4e154, 2e-156],
        ),
    ];
    d.write("big.mtx", &general_mtx(1, &[(0, 0, 2e300)]));
    d.write("eye.mtx", &general_mtx(2, &[(0, 0, 1.0), (1, 1, 1.0)]));
    d.write(
        "top.mtx",
        &general_mtx(
            2,
            &[(0, 0, 1e308), (0, 1, 1e308), (1, 0, 1e308), (1, 1, -1e308)],
        ),
    );
    d.write(
        "cols.mtx",
        &general_mtx(
            2,
            &[(0, 0, 2e-155), (0, 1, 1e155), (1, 0, 1e-155), (1, 1, 3e155)],
        ),
    );
    for (name, rhs, b, x_true) in cases {
        if name != "dad.mtx" {
            d.write(&rhs, &array_mtx(&b));
        }
        let v = json(&d.run(&[
            "solve", name, "--rhs", &rhs, "--format", "json", "-o", "x.mtx",
        ]));
        let x = solution(&d, "x.mtx");
        for (i, (&xi, &ti)) in x.iter().zip(&x_true).enumerate() {
            assert!(
                ((xi - ti) / ti).abs() < 1e-14,
                "{name}: x[{i}] = {xi:e}, true {ti:e}"
            );
        }
        assert!(v["forward_error_bound"].as_f64().unwrap() < 1e-12, "{v}");
    }
    let o = d.run(&["solve", "top.mtx"]);
    assert_error(&o, &["top.mtx", "A 1 overflows", "row 1", "--rhs"]);
}

/// A random 9 x 9 saddle point (audit 7's search, condition number 5.9e15 by
/// numpy; H of order 1e-12) on which unpivoted LDL^T refines to a small
/// backward error but its own error bound says 7: LU with partial pivoting
/// solves it instead, with a bound of 3e-14, and agrees with a dense LU
/// with full pivoting (nalgebra).
#[test]
fn a_saddle_point_on_which_ldlt_is_unstable_falls_back_to_lu() {
    let a = "%%MatrixMarket matrix coordinate real symmetric\n9 9 44\n1 1 1.4675108215841549e-13\n2 1 2.7659176777064804e-13\n2 2 -1.2294430253668693e-12\n3 1 -3.6595966037385431e-13\n3 2 -9.2305109033014052e-13\n3 3 -8.3057028866509432e-13\n4 1 1.233593495594902e-12\n4 2 -1.9591575581701801e-12\n4 3 1.3961557958572905e-13\n4 4 -6.2552870156392391e-13\n5 1 519.49850861583536\n5 2 -727.26999029557987\n5 3 539.71854185933341\n5 4 30.292711507784617\n5 5 -7.5522306300288464e-05\n6 1 130.46295517510592\n6 2 -65.800540340493399\n6 3 -6.9472970980559259\n6 4 -409.3443548851298\n6 6 -1.6795720100482452e-06\n7 1 2.3921843569528201e-13\n7 2 8.0734011093918373e-13\n7 3 -5.3086933983138446e-14\n7 4 1.2797157870960391e-12\n7 5 121.30233647313351\n7 6 83.665433608055608\n7 7 -7.5799056280585286e-13\n8 1 -6.5600917850293933e-13\n8 2 5.0631762664199466e-13\n8 3 3.0231121773441032e-13\n8 4 -1.137706372476745e-12\n8 5 -125.2194395960008\n8 6 320.68504468760136\n8 7 -1.3166751496946834e-13\n8 8 -8.0455148302901598e-13\n9 1 1.1244431284518271e-12\n9 2 -2.5020179846851121e-14\n9 3 1.8973225061870873e-13\n9 4 -6.6598941301675114e-13\n9 5 -1135.7367265893847\n9 6 -68.766261547948432\n9 7 -5.803647086763806e-14\n9 8 5.0168784935875986e-13\n9 9 -4.2391628871537273e-13\n";
    let b = "%%MatrixMarket matrix array real general\n9 1\n-1.4886053356513951\n-0.28082246790659587\n0.96354355816387705\n0.81063215682136536\n0.16883712274528664\n0.48545502178458966\n-1.832976029049822\n0.66937940149399433\n-1.6339108717928821\n";
    let d = Dir::new("solve-unstable-ldlt");
    d.write("a.mtx", a);
    d.write("b.mtx", b);
    let v = json(&d.run(&[
        "solve", "a.mtx", "--rhs", "b.mtx", "--format", "json", "-o", "x.mtx",
    ]));
    assert_eq!(v["factorization"], "lu", "{v}");
    assert!(
        v["kind"].as_str().unwrap().contains("no certain digit"),
        "{v}"
    );
    let bound = v["forward_error_bound"].as_f64().unwrap();
    assert!(bound < 1e-12, "{v}");
    // the same system by a dense LU with full pivoting
    let n = 9;
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for line in a.lines().skip(2) {
        let w: Vec<&str> = line.split_whitespace().collect();
        let (i, j): (usize, usize) = (w[0].parse().unwrap(), w[1].parse().unwrap());
        let x: f64 = w[2].parse().unwrap();
        m[(i - 1, j - 1)] = x;
        m[(j - 1, i - 1)] = x;
    }
    let rhs = nalgebra::DVector::from_iterator(
        n,
        b.lines().skip(2).map(|l| l.trim().parse::<f64>().unwrap()),
    );
    let dense = m.full_piv_lu().solve(&rhs).unwrap();
    let x = solution(&d, "x.mtx");
    let scale = dense.amax();
    for (i, xi) in x.iter().enumerate() {
        assert!(
            (xi - dense[i]).abs() <= 1e-10 * scale,
            "x[{i}] = {xi:e}, dense {:e}",
            dense[i]
        );
    }
}
