/// One component of a disk's displacement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// Horizontal displacement $u_x$ (sigma0).
    Ux,
    /// Vertical displacement $u_y$ (sigma0).
    Uy,
    /// Rotation $\theta$ (rad, counter-clockwise).
    Theta,
}

impl Component {
    /// Short name, as in the CSV columns (`d_x`, `d_y`, `d_theta`).
    pub fn as_str(self) -> &'static str {
        match self {
            Component::Ux => "u_x",
            Component::Uy => "u_y",
            Component::Theta => "theta",
        }
    }
}

/// Numbering of the degrees of freedom: mobile disk i (not a rattler) owns
/// the free dofs `base..base + per_disk`, in the order $(u_x, u_y[, \theta])$.
/// Floor disks are Dirichlet boundaries; floor disk k owns the boundary
/// columns `k * per_disk ..` of $K_{fb}$.
#[derive(Clone, Debug, PartialEq)]
pub struct DofMap {
    base: Vec<Option<usize>>,
    owner: Vec<u32>,
    per_disk: usize,
    n_floor: usize,
}

impl DofMap {
    /// Dofs for the mobile disks that are not rattlers, in ascending order.
    pub fn new(rattler: &[bool], n_floor: usize, per_disk: usize) -> Self {
        assert!(per_disk == 2 || per_disk == 3, "2 or 3 dofs per disk");
        let mut base = Vec::with_capacity(rattler.len());
        let mut owner = Vec::new();
        let mut next = 0;
        for (i, &r) in rattler.iter().enumerate() {
            if r {
                base.push(None);
            } else {
                base.push(Some(next));
                for _ in 0..per_disk {
                    owner.push(i as u32);
                }
                next += per_disk;
            }
        }
        Self {
            base,
            owner,
            per_disk,
            n_floor,
        }
    }

    /// Number of free dofs $N_{dof}$.
    pub fn n_dof(&self) -> usize {
        self.owner.len()
    }

    /// Number of boundary columns (floor disks times dofs per disk).
    pub fn n_boundary(&self) -> usize {
        self.n_floor * self.per_disk
    }

    /// Dofs per disk: 2 without, 3 with tangential springs.
    pub fn per_disk(&self) -> usize {
        self.per_disk
    }

    /// Whether the dofs include rotations.
    pub fn has_rotation(&self) -> bool {
        self.per_disk == 3
    }

    /// The free dof of `component` of mobile disk `i`, `None` for a rattler
    /// (or a rotation without tangential springs).
    #[track_caller]
    pub fn dof(&self, i: u32, component: Component) -> Option<usize> {
        let b = self.base[i as usize]?;
        match component {
            Component::Ux => Some(b),
            Component::Uy => Some(b + 1),
            Component::Theta => self.has_rotation().then_some(b + 2),
        }
    }

    /// The boundary column of `component` of floor disk `k` (`None` for
    /// `Theta` without rotations).
    ///
    /// # Panics
    /// If `k` is not a floor disk (`k >= n_floor`); check with
    /// [`n_boundary`](Self::n_boundary) / [`per_disk`](Self::per_disk).
    #[track_caller]
    pub fn boundary(&self, k: u32, component: Component) -> Option<usize> {
        assert!((k as usize) < self.n_floor, "floor disk {k} out of range");
        let b = k as usize * self.per_disk;
        match component {
            Component::Ux => Some(b),
            Component::Uy => Some(b + 1),
            Component::Theta => self.has_rotation().then_some(b + 2),
        }
    }

    /// Which mobile disk and component a free dof belongs to.
    #[track_caller]
    pub fn owner(&self, dof: usize) -> (u32, Component) {
        let i = self.owner[dof];
        let b = self.base[i as usize].expect("owner has dofs");
        let c = match dof - b {
            0 => Component::Ux,
            1 => Component::Uy,
            _ => Component::Theta,
        };
        (i, c)
    }

    /// Number of mobile disks (rattlers included).
    pub fn n_mobile(&self) -> usize {
        self.base.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rattlers_have_no_dofs_and_owner_inverts_dof() {
        let m = DofMap::new(&[false, true, false], 4, 3);
        assert_eq!(m.n_dof(), 6);
        assert_eq!(m.dof(1, Component::Ux), None);
        assert_eq!(m.dof(2, Component::Theta), Some(5));
        assert_eq!(m.owner(4), (2, Component::Uy));
        assert_eq!(m.boundary(3, Component::Uy), Some(10));
        let f = DofMap::new(&[false, false], 2, 2);
        assert_eq!(f.dof(1, Component::Theta), None);
        assert_eq!(f.owner(3), (1, Component::Uy));
    }
}
