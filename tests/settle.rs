//! `isopile settle` and the DEM.

use crate::util::*;

#[test]
fn settle_small_pile_writes_a_loadable_file() {
    let d = Dir::new("settle-small");
    let o = d.run(&[
        "settle", "--n", "40", "--width", "8", "--kn", "1e3", "--seed", "3", "-o", "p.json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("z "), "{}", stdout(&o));
    let pile = isopile::pile::read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
    assert_eq!(pile.mobile.len(), 40);
    assert!(pile.run.max_kinetic_energy < 1e-15);
}
