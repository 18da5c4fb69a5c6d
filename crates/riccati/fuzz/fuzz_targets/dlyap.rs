//! `riccati::dlyap` and `dlyap_obs` on decoded `(A, W)`: no panic, and an `Ok` answer is
//! finite and within the Stein solver's tolerance.
#![no_main]

use libfuzzer_sys::fuzz_target;
use riccati::lyap::DEFAULT_LYAP_TOL;
use riccati::{dlyap, dlyap_obs};
use riccati_fuzz::{finite, Decoder};

fuzz_target!(|bytes: &[u8]| {
    let mut d = Decoder::new(bytes);
    let n = d.dim(0);
    let a = d.mat_or_misshapen(n, n);
    let w = d.weight(n);
    let solve = if d.flag() { dlyap } else { dlyap_obs };
    if let Ok(sol) = solve(a.as_ref(), w.as_ref()) {
        assert!(finite(&sol.x), "non-finite solution returned");
        assert!(
            sol.residual <= DEFAULT_LYAP_TOL,
            "residual {} above tolerance",
            sol.residual
        );
    }
});
