//! `L` doubles side by side, one per independent problem (a state of a batch), with the
//! arithmetic written lane by lane. Inside a function compiled for AVX-512 or AVX2 (see
//! [`dispatch`](super::dispatch)) each operation becomes one vector instruction; every lane
//! is rounded exactly as the scalar operation would be (no fused multiply-add).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// `L` lanes of `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct F64s<const L: usize>(pub [f64; L]);

impl<const L: usize> F64s<L> {
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F64s([x; L])
    }
    /// Lane `l` of each of `L` rows: `x[rows[l] * stride + col]`.
    #[inline(always)]
    pub fn gather(x: &[f64], rows: &[usize; L], stride: usize, col: usize) -> Self {
        F64s(std::array::from_fn(|l| x[rows[l] * stride + col]))
    }
    /// `f` on every lane (for the rare step that stays scalar).
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        F64s(self.0.map(f))
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F64s(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }
    /// The raw bits of every lane.
    #[inline(always)]
    pub fn to_bits(self) -> [u64; L] {
        self.0.map(f64::to_bits)
    }
    #[inline(always)]
    pub fn from_bits(b: [u64; L]) -> Self {
        F64s(b.map(f64::from_bits))
    }
}

impl<const L: usize> Add for F64s<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
}
impl<const L: usize> Sub for F64s<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| a - b)
    }
}
impl<const L: usize> Mul for F64s<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
}
impl<const L: usize> Div for F64s<L> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}
impl<const L: usize> Mul<f64> for F64s<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.map(|a| a * o)
    }
}
impl<const L: usize> Neg for F64s<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}
impl<const L: usize> AddAssign for F64s<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// A 3-vector of lanes (one 3-vector per problem).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3s<const L: usize> {
    pub x: F64s<L>,
    pub y: F64s<L>,
    pub z: F64s<L>,
}

impl<const L: usize> V3s<L> {
    #[inline(always)]
    pub fn splat(v: &nalgebra::Vector3<f64>) -> Self {
        V3s { x: F64s::splat(v.x), y: F64s::splat(v.y), z: F64s::splat(v.z) }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        V3s { x: F64s::splat(0.0), y: F64s::splat(0.0), z: F64s::splat(0.0) }
    }
    /// The same operations as nalgebra's `cross`.
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        V3s { x: self.y * o.z - self.z * o.y, y: self.z * o.x - self.x * o.z, z: self.x * o.y - self.y * o.x }
    }
    /// The same operations as nalgebra's `dot`.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> F64s<L> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn scale(&self, s: F64s<L>) -> Self {
        V3s { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    /// `c . self` for a constant vector `c` (a row of a constant matrix applied to lanes).
    #[inline(always)]
    pub fn dot_const(&self, c: &nalgebra::Vector3<f64>) -> F64s<L> {
        self.x * c.x + self.y * c.y + self.z * c.z
    }
}

impl<const L: usize> Add for V3s<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3s { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}
impl<const L: usize> Sub for V3s<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3s { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}
impl<const L: usize> Neg for V3s<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3s { x: -self.x, y: -self.y, z: -self.z }
    }
}
