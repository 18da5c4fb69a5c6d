//! Lemma 1, the smallest admissible level and the soft-constrained designs at a decoded level
//! gamma, on decoded state-feedback and general plants: no panic, and `Ok` answers are finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use riccati::{gamma_min_state_feedback, lemma1, soft_robust_design, Plant};
use riccati_fuzz::{finite, Decoder};

fuzz_target!(|bytes: &[u8]| {
    let mut d = Decoder::new(bytes);
    let (nx, nw, nd, nu) = (d.dim(1), d.dim(1), d.dim(1), d.dim(1));
    let plant = if d.flag() {
        let (a, b0, b1, b2) = (d.mat(nx, nx), d.mat(nx, nw), d.mat(nx, nd), d.mat(nx, nu));
        let (q, r) = (d.weight(nx), d.weight(nu));
        Plant::state_feedback(
            a.as_ref(),
            b0.as_ref(),
            b1.as_ref(),
            b2.as_ref(),
            q.as_ref(),
            r.as_ref(),
        )
    } else {
        let (nz, ny) = (d.dim(1), d.dim(1));
        let m = [
            d.mat(nx, nx),
            d.mat(nx, nw),
            d.mat(nx, nd),
            d.mat(nx, nu),
            d.mat(nz, nx),
            d.mat(nz, nu),
            d.mat(ny, nx),
            d.mat(ny, nw),
            d.mat(ny, nd),
        ];
        Plant::new(
            m[0].as_ref(),
            m[1].as_ref(),
            m[2].as_ref(),
            m[3].as_ref(),
            m[4].as_ref(),
            m[5].as_ref(),
            m[6].as_ref(),
            m[7].as_ref(),
            m[8].as_ref(),
        )
    };
    let Ok(plant) = plant else { return };
    let gamma = d.scalar();
    if let Ok(l) = lemma1(&plant, gamma) {
        assert!(finite(&l.p) && finite(&l.f) && finite(&l.e), "non-finite Lemma 1 gains");
        assert!(l.dare.spectral_radius < 1.0);
    }
    if let Ok(design) = soft_robust_design(&plant, gamma, None) {
        let k = &design.controller;
        assert!(
            finite(&k.ak) && finite(&k.bk) && finite(&k.ck) && finite(&k.dk),
            "non-finite design"
        );
    }
    if d.flag() {
        let rel_tol = d.scalar();
        if let Ok(g) = gamma_min_state_feedback(&plant, rel_tol) {
            assert!(g.gamma.is_finite() && g.gamma > 0.0, "gamma_min {}", g.gamma);
            assert!(g.bracket.lo <= g.gamma);
        }
    }
});
