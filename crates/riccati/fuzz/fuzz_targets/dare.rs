//! `riccati::dare` on decoded `(A, B, Q, R, S, options)`: no panic, and an `Ok` answer is
//! finite, within its residual tolerance and stabilizing.
#![no_main]

use libfuzzer_sys::fuzz_target;
use riccati::{dare, DareOptions, Method};
use riccati_fuzz::{finite, Decoder};

fuzz_target!(|bytes: &[u8]| {
    let mut d = Decoder::new(bytes);
    let (n, m) = (d.dim(1), d.dim(1));
    let a = d.mat_or_misshapen(n, n);
    let b = d.mat_or_misshapen(n, m);
    let q = d.weight(n);
    let r = d.weight(m);
    let s = if d.flag() { Some(d.mat_or_misshapen(n, m)) } else { None };
    let mut opts = DareOptions::default();
    opts.method = match d.byte() % 3 {
        0 => Method::Auto,
        1 => Method::Doubling,
        _ => Method::OrderedQz,
    };
    if d.flag() {
        opts.maximizer_inputs = Some(usize::from(d.byte() % 6));
    }
    if d.byte() % 8 == 0 {
        opts.residual_tol = d.scalar();
        opts.max_iter = usize::from(d.byte());
    }
    if let Ok(sol) = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        s.as_ref().map(|s| s.as_ref()),
        &opts,
    ) {
        assert!(finite(&sol.x) && finite(&sol.gain), "non-finite solution returned");
        assert!(
            sol.residual <= opts.residual_tol,
            "residual {} above tolerance",
            sol.residual
        );
        assert!(
            sol.spectral_radius < 1.0,
            "closed loop not stable: {}",
            sol.spectral_radius
        );
    }
});
