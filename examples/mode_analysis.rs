//! Which modes carry the push response of a pile (README § Soft modes):
//! the static response $d = \sum_k c_k v_k$ in the eigenbasis of $K$
//! (mass off, so $c_k = v_k \cdot f / \lambda_k$), with
//! - the cumulative share of $|d|^2$ carried by the lowest modes,
//! - the modes that carry most of $|d|^2$,
//! - the horizontal drift of the upper pile (mean $d_x$ of the disks in
//!   the upper half) and the share of it each mode carries,
//!   $c_k \langle v_{k,x} \rangle_{up} / \langle d_x \rangle_{up}$.
//!
//! ```text
//! cargo run --release --example mode_analysis -- PILE.json [COUNT]
//! ```
use isopile::modes::{EigenSolver, Mass, ModesParams, soft_modes};
use isopile::pile::{ImportOptions, load};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: mode_analysis PILE [COUNT]")?;
    let count: usize = std::env::args().nth(2).map_or(Ok(4000), |s| s.parse())?;
    let pile = load(std::path::Path::new(&path), &ImportOptions::default())?.pile;
    let m = soft_modes(
        &pile,
        &ModesParams {
            count,
            mass: Mass::Off,
            solver: EigenSolver::Dense,
            ..Default::default()
        },
    )?;
    let push = m.push.as_ref().map_err(|e| e.clone())?;
    println!(
        "{path}: {} dofs, site {}, |d| = {:.4}",
        m.n_dof, push.site, push.norm
    );
    // cumulative |d|^2
    let mut cum = 0.0;
    let mut marks = vec![];
    for (k, mode) in m.modes.iter().enumerate() {
        cum += mode.push_overlap.unwrap_or(0.0);
        for (i, &t) in [1usize, 10, 50, 100, 500].iter().enumerate() {
            if k + 1 == t {
                marks.push(format!("{t}: {cum:.3}"));
            }
            let _ = i;
        }
    }
    println!("share of |d|^2 in the lowest modes: {}", marks.join(", "));
    for q in [0.5, 0.9] {
        let mut c = 0.0;
        let k = m
            .modes
            .iter()
            .position(|x| {
                c += x.push_overlap.unwrap_or(0.0);
                c >= q
            })
            .map_or("more than computed".into(), |k| (k + 1).to_string());
        println!("modes for {q} of |d|^2: {k}");
    }
    // drift of the upper half
    let y_max = pile.mobile.iter().map(|d| d.y).fold(0.0, f64::max);
    let upper: Vec<usize> = (0..pile.mobile.len())
        .filter(|&i| pile.mobile[i].y > 0.5 * y_max && !m.rattlers.contains(&(i as u32)))
        .collect();
    let mean_x =
        |shape: &[[f64; 3]]| upper.iter().map(|&i| shape[i][0]).sum::<f64>() / upper.len() as f64;
    let drift: f64 = m
        .modes
        .iter()
        .map(|x| x.push_coefficient.unwrap_or(0.0) * mean_x(&x.shape))
        .sum();
    println!(
        "upper-half drift <d_x> = {drift:.4e} (from the modes; {} disks)",
        upper.len()
    );
    // far-field vertical response: disks more than L/6 from the site in x
    let xs = pile.floor[push.site as usize].x;
    let far: Vec<usize> = (0..pile.mobile.len())
        .filter(|&i| {
            let dx = isopile::math::min_image(pile.mobile[i].x - xs, pile.width).0;
            dx.abs() > pile.width / 6.0 && !m.rattlers.contains(&(i as u32))
        })
        .collect();
    let near: Vec<usize> = (0..pile.mobile.len())
        .filter(|&i| !far.contains(&i) && !m.rattlers.contains(&(i as u32)))
        .collect();
    // truncation error of d_y = sum over the lowest K modes, far and near
    let d_y = |set: &[usize], upto: usize| -> Vec<f64> {
        set.iter()
            .map(|&i| {
                m.modes[..upto]
                    .iter()
                    .map(|x| x.push_coefficient.unwrap_or(0.0) * x.shape[i][1])
                    .sum()
            })
            .collect()
    };
    let all = m.modes.len();
    for (name, set) in [("far field (|dx| > L/6)", &far), ("near field", &near)] {
        let exact = d_y(set, all);
        let norm = exact.iter().map(|v| v * v).sum::<f64>().sqrt();
        let errs: Vec<String> = [1usize, 10, 50, 100, 500]
            .iter()
            .map(|&kk| {
                let t = d_y(set, kk.min(all));
                let e = exact
                    .iter()
                    .zip(&t)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                format!("{kk}: {:.2}", e / norm)
            })
            .collect();
        println!(
            "{name}: {} disks, mean |d_y| = {:.3e}; relative error of d_y from the lowest K modes: {}",
            set.len(),
            exact.iter().map(|v| v.abs()).sum::<f64>() / set.len() as f64,
            errs.join(", ")
        );
    }
    let far_share: Vec<f64> = m
        .modes
        .iter()
        .map(|x| {
            let c = x.push_coefficient.unwrap_or(0.0);
            far.iter()
                .map(|&i| (c * x.shape[i][1]).powi(2))
                .sum::<f64>()
        })
        .collect();
    let far_total: f64 = far_share.iter().sum();
    let far_share: Vec<f64> = far_share.iter().map(|v| v / far_total).collect();
    let mut rows: Vec<(usize, f64, f64)> = m
        .modes
        .iter()
        .enumerate()
        .map(|(k, x)| {
            (
                k,
                x.push_overlap.unwrap_or(0.0),
                x.push_coefficient.unwrap_or(0.0) * mean_x(&x.shape) / drift,
            )
        })
        .collect();
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    println!(
        "| mode | lambda | participation | x / y / theta | share of abs(d)^2 | share of the drift | share of far-field (c v_y)^2 |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut top: Vec<usize> = rows.iter().take(6).map(|r| r.0).collect();
    for k in [0, 1] {
        if k < m.modes.len() && !top.contains(&k) {
            top.push(k);
        }
    }
    let mut by_drift = rows.clone();
    by_drift.sort_by(|a, b| b.2.abs().total_cmp(&a.2.abs()));
    for r in by_drift.iter().take(4) {
        if !top.contains(&r.0) {
            top.push(r.0);
        }
    }
    let mut by_far: Vec<usize> = (0..far_share.len()).collect();
    by_far.sort_by(|&a, &b| far_share[b].abs().total_cmp(&far_share[a].abs()));
    for &k in by_far.iter().take(4) {
        if !top.contains(&k) {
            top.push(k);
        }
    }
    top.sort();
    for k in top {
        let x = &m.modes[k];
        let r = rows.iter().find(|r| r.0 == k).unwrap();
        println!(
            "| {k} | {:.4e} | {:.3} | {:.2} / {:.2} / {:.2} | {:.3} | {:.3} | {:.3} |",
            x.eigenvalue,
            x.participation,
            x.share[0],
            x.share[1],
            x.share[2],
            r.1,
            r.2,
            far_share[k]
        );
    }
    Ok(())
}
