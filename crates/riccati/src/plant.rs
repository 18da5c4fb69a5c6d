//! The plant of the paper's equation (ss), with validated shapes.
//!
//! ```text
//! x+ = A x + B0 w + B1 d + B2 u        w ~ N(0, I), d the causal adversary
//! z  = C1 x + D12 u
//! y  = C2 x + D20 w + D21 d
//! ```
//!
//! Three special cases have their own constructors: state feedback (`C2 = I`, `D20 = 0`,
//! `D21 = 0`, cost `x'Qx + u'Ru`), state prediction (`B2 = I`, `C1 = I`, `D12 = 0`: a predictor
//! gain `L` is the static output feedback `u = L y`, whose closed loop is the error system
//! `e+ = (A + L C2) e + (B0 + L D20) w + (B1 + L D21) d`, `z = e`), and general output feedback.

use crate::check;
use crate::error::{Error, Result};
use faer::{Mat, MatRef, Side};

/// Which synthesis problem the plant poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlantKind {
    /// `C2 = I`, `D20 = 0`, `D21 = 0`: the controller sees the state (Lemma 1).
    StateFeedback,
    /// `B2 = I`, `C1 = I`, `D12 = 0`: the "controller" is a predictor gain (Section 4).
    StatePrediction,
    /// The general case (Lemma 2 with Algorithm 1).
    OutputFeedback,
}

impl PlantKind {
    /// Every kind, in the order inference tries them ([`Plant::new`]).
    pub const ALL: [PlantKind; 3] = [
        PlantKind::StateFeedback,
        PlantKind::StatePrediction,
        PlantKind::OutputFeedback,
    ];

    /// The kind's name, as bindings and tables spell it: `"state_feedback"`,
    /// `"state_prediction"` or `"output_feedback"` (the one place these names are defined).
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::StateFeedback => "state_feedback",
            PlantKind::StatePrediction => "state_prediction",
            PlantKind::OutputFeedback => "output_feedback",
        }
    }
}

impl std::fmt::Display for PlantKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PlantKind {
    type Err = Error;

    /// The kind named `s` ([`PlantKind::name`]); [`Error::InvalidArgument`] naming `kind`
    /// otherwise.
    fn from_str(s: &str) -> Result<Self> {
        PlantKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| Error::InvalidArgument {
                name: "kind",
                reason: format!("must be 'state_feedback', 'state_prediction' or 'output_feedback', got {s:?}"),
            })
    }
}

/// A discrete-time LTI plant `(A, B0, B1, B2, C1, D12, C2, D20, D21)`.
#[derive(Debug, Clone)]
pub struct Plant {
    /// State matrix, `nx x nx`.
    pub a: Mat<f64>,
    /// Noise input, `nx x nw`.
    pub b0: Mat<f64>,
    /// Adversary input, `nx x nd`.
    pub b1: Mat<f64>,
    /// Control input, `nx x nu`.
    pub b2: Mat<f64>,
    /// Performance output from the state, `nz x nx`.
    pub c1: Mat<f64>,
    /// Performance output from the control, `nz x nu`.
    pub d12: Mat<f64>,
    /// Measurement from the state, `ny x nx`.
    pub c2: Mat<f64>,
    /// Measurement noise, `ny x nw`.
    pub d20: Mat<f64>,
    /// Adversary on the measurement, `ny x nd`.
    pub d21: Mat<f64>,
    /// The problem this plant poses.
    pub kind: PlantKind,
}

impl Plant {
    /// A general plant; shapes and finiteness are checked, the kind is inferred
    /// ([`PlantKind::StateFeedback`] when `C2 = I`, `D20 = 0`, `D21 = 0`; else
    /// [`PlantKind::StatePrediction`] when `B2 = I`, `C1 = I`, `D12 = 0`; else output
    /// feedback). Another consistent kind is requested with [`Plant::with_kind`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        a: MatRef<'_, f64>,
        b0: MatRef<'_, f64>,
        b1: MatRef<'_, f64>,
        b2: MatRef<'_, f64>,
        c1: MatRef<'_, f64>,
        d12: MatRef<'_, f64>,
        c2: MatRef<'_, f64>,
        d20: MatRef<'_, f64>,
        d21: MatRef<'_, f64>,
    ) -> Result<Self> {
        let nx = check::square("A", a)?;
        let named = [
            ("B0", b0),
            ("B1", b1),
            ("B2", b2),
            ("C1", c1),
            ("D12", d12),
            ("C2", c2),
            ("D20", d20),
            ("D21", d21),
        ];
        check::finite("A", a)?;
        for (name, m) in named {
            check::finite(name, m)?;
        }
        let (nw, nd, nu) = (b0.ncols(), b1.ncols(), b2.ncols());
        let (nz, ny) = (c1.nrows(), c2.nrows());
        rows_match("B0", b0, nx)?;
        rows_match("B1", b1, nx)?;
        rows_match("B2", b2, nx)?;
        check::shape("C1", c1, nz, nx)?;
        check::shape("D12", d12, nz, nu)?;
        check::shape("C2", c2, ny, nx)?;
        check::shape("D20", d20, ny, nw)?;
        check::shape("D21", d21, ny, nd)?;
        for (name, k) in [("B0", nw), ("B1", nd), ("B2", nu), ("C1", nz), ("C2", ny)] {
            if k == 0 {
                return Err(Error::ShapeMismatch {
                    name,
                    expected: "at least one column/row".into(),
                    got: "0".into(),
                });
            }
        }
        let mut p = Self {
            a: a.to_owned(),
            b0: b0.to_owned(),
            b1: b1.to_owned(),
            b2: b2.to_owned(),
            c1: c1.to_owned(),
            d12: d12.to_owned(),
            c2: c2.to_owned(),
            d20: d20.to_owned(),
            d21: d21.to_owned(),
            kind: PlantKind::OutputFeedback,
        };
        p.kind = p.infer_kind();
        Ok(p)
    }

    /// State feedback `x+ = A x + B0 w + B1 d + B2 u` with cost `x'Qx + u'Ru`
    /// (`C1 = [Q^1/2; 0]`, `D12 = [0; R^1/2]`, `C2 = I`, `D20 = 0`, `D21 = 0`).
    ///
    /// `Q` must be symmetric positive semidefinite and `R` symmetric positive definite.
    pub fn state_feedback(
        a: MatRef<'_, f64>,
        b0: MatRef<'_, f64>,
        b1: MatRef<'_, f64>,
        b2: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
    ) -> Result<Self> {
        let nx = check::square("A", a)?;
        let nu = b2.ncols();
        check::shape("Q", q, nx, nx)?;
        check::shape("R", r, nu, nu)?;
        let qh = psd_sqrt("Q", q, false)?;
        let rh = psd_sqrt("R", r, true)?;
        let (c1, d12) = stack_cost(qh.as_ref(), rh.as_ref());
        let (nw, nd) = (b0.ncols(), b1.ncols());
        let p = Self::new(
            a,
            b0,
            b1,
            b2,
            c1.as_ref(),
            d12.as_ref(),
            Mat::<f64>::identity(nx, nx).as_ref(),
            Mat::<f64>::zeros(nx, nw).as_ref(),
            Mat::<f64>::zeros(nx, nd).as_ref(),
        )?;
        p.with_kind(PlantKind::StateFeedback)
    }

    /// State prediction `x+ = A x + B0 w + B1 d`, `y = C2 x + D20 w + D21 d`, cost `|x - xhat|^2`
    /// (`B2 = I`, `C1 = I`, `D12 = 0`).
    pub fn state_prediction(
        a: MatRef<'_, f64>,
        b0: MatRef<'_, f64>,
        b1: MatRef<'_, f64>,
        c2: MatRef<'_, f64>,
        d20: MatRef<'_, f64>,
        d21: MatRef<'_, f64>,
    ) -> Result<Self> {
        let nx = check::square("A", a)?;
        let eye = Mat::<f64>::identity(nx, nx);
        let p = Self::new(
            a,
            b0,
            b1,
            eye.as_ref(),
            eye.as_ref(),
            Mat::<f64>::zeros(nx, nx).as_ref(),
            c2,
            d20,
            d21,
        )?;
        // With C2 = I, D20 = 0, D21 = 0 inference says state feedback; the constructor names
        // the problem, and the structure B2 = C1 = I, D12 = 0 holds by construction.
        p.with_kind(PlantKind::StatePrediction)
    }

    /// State dimension.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }
    /// Noise dimension.
    pub fn nw(&self) -> usize {
        self.b0.ncols()
    }
    /// Adversary dimension.
    pub fn nd(&self) -> usize {
        self.b1.ncols()
    }
    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.b2.ncols()
    }
    /// Measurement dimension.
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }
    /// Performance-output dimension.
    pub fn nz(&self) -> usize {
        self.c1.nrows()
    }

    /// `Q = C1'C1`.
    pub fn q(&self) -> Mat<f64> {
        self.c1.transpose() * &self.c1
    }
    /// `R = D12'D12`.
    pub fn r(&self) -> Mat<f64> {
        self.d12.transpose() * &self.d12
    }
    /// `S = C1'D12` (zero under the paper's assumption; kept general here).
    pub fn s(&self) -> Mat<f64> {
        self.c1.transpose() * &self.d12
    }

    /// Whether the matrices have the structure of `kind`:
    ///
    /// ```text
    /// StateFeedback:    C2 = I, D20 = 0, D21 = 0      (exactly, entry by entry)
    /// StatePrediction:  B2 = I, C1 = I, D12 = 0
    /// OutputFeedback:   always (every plant is a general output-feedback problem)
    /// ```
    ///
    /// The structures overlap: a plant with `B2 = C1 = I`, `D12 = 0` and `C2 = I`,
    /// `D20 = D21 = 0` (a predictor that measures the state exactly) has both of the first two.
    pub fn has_structure_of(&self, kind: PlantKind) -> bool {
        let eye = |m: &Mat<f64>, n: usize| {
            m.nrows() == n && m.ncols() == n && (m - Mat::<f64>::identity(n, n)).norm_max() == 0.0
        };
        let nx = self.nx();
        match kind {
            PlantKind::StateFeedback => eye(&self.c2, nx) && self.d20.norm_max() == 0.0 && self.d21.norm_max() == 0.0,
            PlantKind::StatePrediction => eye(&self.b2, nx) && eye(&self.c1, nx) && self.d12.norm_max() == 0.0,
            PlantKind::OutputFeedback => true,
        }
    }

    /// The same plant posed as the problem `kind`.
    ///
    /// The one rule for the kind of a plant: an explicitly requested kind is honoured exactly
    /// when the matrices have its structure ([`Plant::has_structure_of`]); inference (in
    /// [`Plant::new`]) picks the first structure present in the order `StateFeedback`,
    /// `StatePrediction`, `OutputFeedback`. So a plant with both structures infers as state
    /// feedback but may be requested as state prediction, and any plant may be requested as
    /// output feedback. Fails with [`Error::InvalidArgument`] (argument `kind`) naming the
    /// structure that is missing.
    pub fn with_kind(mut self, kind: PlantKind) -> Result<Self> {
        if !self.has_structure_of(kind) {
            let need = match kind {
                PlantKind::StateFeedback => "state_feedback needs C2 = I, D20 = 0, D21 = 0",
                _ => "state_prediction needs B2 = I, C1 = I, D12 = 0",
            };
            return Err(Error::InvalidArgument {
                name: "kind",
                reason: format!(
                    "plant matrices do not have the structure of the requested kind ({need}); inferred {:?}",
                    self.infer_kind()
                ),
            });
        }
        self.kind = kind;
        Ok(self)
    }

    fn infer_kind(&self) -> PlantKind {
        // OutputFeedback, last in ALL, has every plant's structure: the search always ends.
        PlantKind::ALL
            .into_iter()
            .find(|&k| self.has_structure_of(k))
            .unwrap_or(PlantKind::OutputFeedback)
    }
}

fn rows_match(name: &'static str, m: MatRef<'_, f64>, nx: usize) -> Result<()> {
    if m.nrows() != nx {
        return Err(Error::ShapeMismatch {
            name,
            expected: format!("({nx}, k)"),
            got: check::shape_str(m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// Symmetric square root `V diag(sqrt(l)) V'` of a PSD matrix (PD when `strict`).
fn psd_sqrt(name: &'static str, m: MatRef<'_, f64>, strict: bool) -> Result<Mat<f64>> {
    let m = check::symmetric(name, m, check::DEFAULT_SYMMETRY_TOL)?;
    if m.nrows() == 0 {
        // Nothing to factor; the plant's shape check names the empty input.
        return Ok(Mat::zeros(0, 0));
    }
    let evd = m.self_adjoint_eigen(Side::Lower).map_err(|_| Error::NotConverged {
        what: "symmetric eigendecomposition",
        iterations: 0,
        last_change: f64::NAN,
    })?;
    let (u, s) = (evd.U(), evd.S());
    let n = m.nrows();
    let scale = (0..n).map(|i| s[i].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let lo = (0..n).map(|i| s[i]).fold(f64::INFINITY, f64::min);
    let floor = 1e3 * f64::EPSILON * scale;
    if lo < -floor || (strict && lo <= floor) {
        let need = if strict {
            "positive definite"
        } else {
            "positive semidefinite"
        };
        return Err(Error::InvalidArgument {
            name,
            reason: format!("must be {need}, smallest eigenvalue {lo:.3e}"),
        });
    }
    let root = Mat::from_fn(n, n, |i, j| {
        (0..n).map(|k| u[(i, k)] * s[k].max(0.0).sqrt() * u[(j, k)]).sum()
    });
    Ok(root)
}

/// `C1 = [Q^1/2; 0]`, `D12 = [0; R^1/2]`.
fn stack_cost(qh: MatRef<'_, f64>, rh: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
    let (nx, nu) = (qh.nrows(), rh.nrows());
    let c1 = Mat::from_fn(nx + nu, nx, |i, j| if i < nx { qh[(i, j)] } else { 0.0 });
    let d12 = Mat::from_fn(nx + nu, nu, |i, j| if i < nx { 0.0 } else { rh[(i - nx, j)] });
    (c1, d12)
}
