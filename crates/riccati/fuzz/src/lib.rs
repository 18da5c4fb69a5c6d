//! Decoding fuzzer bytes into bounded problems for the `riccati` entry points, and the checks
//! every target applies to an `Ok` answer.
//!
//! Matrix orders are at most [`MAX_DIM`] so that each input runs in well under a millisecond
//! and a slow input means a real hang, not a large problem. Entries are drawn mostly from a
//! table of hard values (0, +-1, tiny, huge, subnormal, NaN, +-inf) and from `m * 10^e` with a
//! wide exponent, so that the fuzzer reaches rank deficiency, bad scaling and non-finite data
//! quickly; one byte in sixteen selects a raw 8-byte `f64`.

use faer::Mat;

/// Largest order of any decoded matrix (dimensions are drawn from `0..=MAX_DIM`).
pub const MAX_DIM: usize = 4;

/// A cursor over the fuzzer's bytes; reads past the end yield zeros.
pub struct Decoder<'a> {
    bytes: &'a [u8],
    pos: usize,
}

const SPECIAL: [f64; 16] = [
    0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-8,
    1e8,
    1e-300,
    1e300,
    f64::MIN_POSITIVE,
    5e-324,
    f64::MAX,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1.0 + f64::EPSILON,
];

impl<'a> Decoder<'a> {
    /// Start at the first byte.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        let b = self.bytes.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// A dimension in `0..=MAX_DIM`; `min` raises the floor (e.g. 1 for well-formed inputs).
    pub fn dim(&mut self, min: usize) -> usize {
        min + usize::from(self.byte()) % (MAX_DIM + 1 - min)
    }

    /// A boolean.
    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// One scalar: a hard value, `m * 10^e` (`e` in `-12..=12`, occasionally `-300..=300`),
    /// or a raw `f64`.
    pub fn scalar(&mut self) -> f64 {
        let tag = self.byte();
        match tag >> 4 {
            0..=4 => SPECIAL[usize::from(tag & 15)],
            5 => {
                let raw: [u8; 8] = std::array::from_fn(|_| self.byte());
                f64::from_le_bytes(raw)
            }
            6 => {
                let m = f64::from(self.byte() as i8) / 64.0;
                m * 10f64.powi(i32::from(self.byte() as i8) * 300 / 128)
            }
            _ => {
                let m = f64::from(self.byte() as i8) / 32.0;
                m * 10f64.powi(i32::from(tag & 15) * 2 - 15 + i32::from(self.byte() % 3))
            }
        }
    }

    /// A finite scalar (non-finite draws become 0), for values that must be usable.
    pub fn finite_scalar(&mut self) -> f64 {
        let v = self.scalar();
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }

    /// An `r x c` matrix of [`Decoder::scalar`]s.
    pub fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
        let mut m = Mat::zeros(r, c);
        for j in 0..c {
            for i in 0..r {
                m[(i, j)] = self.scalar();
            }
        }
        m
    }

    /// An `r x c` matrix, or with one byte in eight a matrix of some other shape (to exercise
    /// the shape checks).
    pub fn mat_or_misshapen(&mut self, r: usize, c: usize) -> Mat<f64> {
        if self.byte() % 8 == 0 {
            let (r2, c2) = (self.dim(0), self.dim(0));
            self.mat(r2, c2)
        } else {
            self.mat(r, c)
        }
    }

    /// `M'M` of a decoded `n x n` matrix, or the matrix itself (often not symmetric).
    pub fn weight(&mut self, n: usize) -> Mat<f64> {
        let m = self.mat_or_misshapen(n, n);
        if self.flag() && m.nrows() == m.ncols() {
            m.transpose() * &m
        } else {
            m
        }
    }
}

/// `true` when every entry is finite.
pub fn finite(m: &Mat<f64>) -> bool {
    m.col_iter().all(|c| c.iter().all(|v| v.is_finite()))
}

/// Spectral radius measured here; `None` when the eigenvalue iteration fails.
pub fn spectral_radius(a: &Mat<f64>) -> Option<f64> {
    if a.nrows() == 0 {
        return Some(0.0);
    }
    let eig = a.eigenvalues().ok()?;
    Some(eig.iter().map(|z| z.norm()).fold(0.0, f64::max))
}
