//! The 14 standard dynamic parameters of a joint (paper eq. 3), in Khalil's order.

/// Number of standard parameters per joint: 10 inertial, the rotor inertia `Ia`,
/// viscous and Coulomb friction, and the offset.
pub const N_STD: usize = 14;
/// Number of inertial parameters per link (`XX .. M`).
pub const N_INERTIAL: usize = 10;

/// Names of the standard parameters, in the column order of the standard regressor
/// (paper eq. 3: `XX XY XZ YY YZ ZZ MX MY MZ M Ia Fv Fc OFF`).
pub const STD_NAMES: [&str; N_STD] = [
    "XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M", "Ia", "Fv", "Fc", "OFF",
];

/// Index of each parameter inside a joint's block of 14.
pub mod idx {
    pub const XX: usize = 0;
    pub const XY: usize = 1;
    pub const XZ: usize = 2;
    pub const YY: usize = 3;
    pub const YZ: usize = 4;
    pub const ZZ: usize = 5;
    pub const MX: usize = 6;
    pub const MY: usize = 7;
    pub const MZ: usize = 8;
    pub const M: usize = 9;
    pub const IA: usize = 10;
    pub const FV: usize = 11;
    pub const FC: usize = 12;
    pub const OFF: usize = 13;
}

/// Standard parameters of one joint and its link, SI units, expressed at the origin of
/// frame j in the axes of frame j. `XY XZ YZ` are the off-diagonal entries of the inertia
/// tensor (Khalil's convention: `XY = -∫ x y dm`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StandardParams(pub [f64; N_STD]);

impl StandardParams {
    pub fn get(&self, i: usize) -> f64 {
        self.0[i]
    }
    pub fn mass(&self) -> f64 {
        self.0[idx::M]
    }
    /// First moments `(MX, MY, MZ)`.
    pub fn first_moment(&self) -> [f64; 3] {
        [self.0[idx::MX], self.0[idx::MY], self.0[idx::MZ]]
    }
    /// Inertia tensor at the frame origin as a row-major 3x3.
    pub fn inertia(&self) -> [[f64; 3]; 3] {
        let p = &self.0;
        [
            [p[idx::XX], p[idx::XY], p[idx::XZ]],
            [p[idx::XY], p[idx::YY], p[idx::YZ]],
            [p[idx::XZ], p[idx::YZ], p[idx::ZZ]],
        ]
    }
}

/// Name of standard parameter `k` of joint `j` (0-based), e.g. `ZZ2` for `(5, 1)`.
pub fn std_name(k: usize, j: usize) -> String {
    format!("{}{}", STD_NAMES[k], j + 1)
}

/// Name of the column `c` of the standard regressor (`c = 14 j + k`).
pub fn std_column_name(c: usize) -> String {
    std_name(c % N_STD, c / N_STD)
}

/// Index of a parameter name (`"Fc"`), case-sensitive as in the file format.
pub fn param_index(name: &str) -> Option<usize> {
    STD_NAMES.iter().position(|n| *n == name)
}
