//! The plant and controller constructors, the closed loop and its evaluation (nominal cost,
//! soft cost, H-infinity norm) on decoded, often malformed, matrices: no panic, and `Ok`
//! figures are finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use riccati::{closed_loop, hinf_norm, nominal_cost, soft_cost, Controller, Plant};
use riccati_fuzz::Decoder;

fuzz_target!(|bytes: &[u8]| {
    let mut d = Decoder::new(bytes);
    let (nx, nw, nd, nu, nz, ny) = (d.dim(0), d.dim(0), d.dim(0), d.dim(0), d.dim(0), d.dim(0));
    let m: Vec<_> = [
        (nx, nx),
        (nx, nw),
        (nx, nd),
        (nx, nu),
        (nz, nx),
        (nz, nu),
        (ny, nx),
        (ny, nw),
        (ny, nd),
    ]
    .into_iter()
    .map(|(r, c)| d.mat_or_misshapen(r, c))
    .collect();
    let plant = match d.byte() % 3 {
        0 => Plant::new(
            m[0].as_ref(),
            m[1].as_ref(),
            m[2].as_ref(),
            m[3].as_ref(),
            m[4].as_ref(),
            m[5].as_ref(),
            m[6].as_ref(),
            m[7].as_ref(),
            m[8].as_ref(),
        ),
        1 => {
            let q = d.weight(nx);
            let r = d.weight(nu);
            Plant::state_feedback(
                m[0].as_ref(),
                m[1].as_ref(),
                m[2].as_ref(),
                m[3].as_ref(),
                q.as_ref(),
                r.as_ref(),
            )
        }
        _ => Plant::state_prediction(
            m[0].as_ref(),
            m[1].as_ref(),
            m[2].as_ref(),
            m[6].as_ref(),
            m[7].as_ref(),
            m[8].as_ref(),
        ),
    };
    let nk = d.dim(0);
    let k = if d.flag() {
        Controller::static_gain(d.mat_or_misshapen(nu, ny).as_ref())
    } else {
        let (ak, bk, ck, dk) = (
            d.mat_or_misshapen(nk, nk),
            d.mat_or_misshapen(nk, ny),
            d.mat_or_misshapen(nu, nk),
            d.mat_or_misshapen(nu, ny),
        );
        Controller::new(ak.as_ref(), bk.as_ref(), ck.as_ref(), dk.as_ref())
    };
    let (Ok(plant), Ok(k)) = (plant, k) else { return };
    let Ok(cl) = closed_loop(&plant, &k) else { return };
    if let Ok(nc) = nominal_cost(&cl) {
        assert!(nc.is_finite(), "nominal cost {nc}");
    }
    let gamma = d.scalar();
    if let Ok(s) = soft_cost(&cl, gamma) {
        assert!(
            s.cost.is_finite() && s.power.is_finite() && s.power >= 0.0,
            "soft cost {} power {}",
            s.cost,
            s.power
        );
    }
    if d.flag() {
        if let Ok(h) = hinf_norm(&cl, 1e-6) {
            assert!(h.norm.is_finite() && h.norm >= 0.0, "hinf norm {}", h.norm);
        }
    }
});
