//! The fixed-size path against the dynamic `riccati` crate (ordered QZ or doubling on faer, a
//! different implementation), closed forms, and problems that must be refused.

use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use riccati_fixed::{certify, dare, lemma1, spectral_radius, stein, DareOptions, Error, SMatrix};

fn to_faer<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

fn rel_diff<const R: usize, const C: usize>(x: &SMatrix<f64, R, C>, y: &Mat<f64>) -> f64 {
    let d = to_faer(x) - y;
    d.norm_l2() / y.norm_l2()
}

fn uniform<const R: usize, const C: usize>(rng: &mut ChaCha8Rng, half_width: f64) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|_, _| rng.gen_range(-half_width..half_width))
}

/// A uniform in +-1.2/sqrt(n), B uniform in +-1, Q = I, R = I: the benchmark's problems.
fn problem<const N: usize, const M: usize>(seed: u64) -> (SMatrix<f64, N, N>, SMatrix<f64, N, M>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (uniform(&mut rng, 1.2 / (N as f64).sqrt()), uniform(&mut rng, 1.0))
}

fn dynamic<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
    s: Option<&SMatrix<f64, N, M>>,
    opts: &riccati::DareOptions,
) -> riccati::Result<riccati::DareSolution> {
    let s = s.map(to_faer);
    // The general path: `riccati::dare` would otherwise answer these sizes with this crate.
    let mut opts = *opts;
    opts.fast_path = false;
    riccati::dare(
        to_faer(a).as_ref(),
        to_faer(b).as_ref(),
        to_faer(q).as_ref(),
        to_faer(r).as_ref(),
        s.as_ref().map(|s| s.as_ref()),
        &opts,
    )
}

#[test]
fn scalar_dare_is_the_golden_ratio_in_both_precisions() {
    let golden = (1.0 + 5f64.sqrt()) / 2.0;
    let one = SMatrix::<f64, 1, 1>::new(1.0);
    let x = dare(&one, &one, &one, &one, None, &DareOptions::default()).unwrap().x[(0, 0)];
    assert!((x - golden).abs() <= 4.0 * f64::EPSILON, "{x}");
    let one = SMatrix::<f32, 1, 1>::new(1.0);
    let x = dare(&one, &one, &one, &one, None, &DareOptions::default()).unwrap().x[(0, 0)];
    assert!((x as f64 - golden).abs() <= 4.0 * f32::EPSILON as f64, "{x}");
}

fn agrees_with_dynamic<const N: usize, const M: usize>(seeds: core::ops::Range<u64>) {
    let (q, r) = (SMatrix::<f64, N, N>::identity(), SMatrix::<f64, M, M>::identity());
    for seed in seeds {
        let (a, b) = problem::<N, M>(seed);
        let fixed = dare(&a, &b, &q, &r, None, &DareOptions::default());
        let dynamic = dynamic(&a, &b, &q, &r, None, &riccati::DareOptions::default());
        match (fixed, dynamic) {
            (Ok(f), Ok(d)) => {
                assert!(
                    rel_diff(&f.x, &d.x) < 1e-11,
                    "n={N} seed={seed}: X differs by {:e}",
                    rel_diff(&f.x, &d.x)
                );
                assert!(rel_diff(&f.gain, &d.gain) < 1e-10, "n={N} seed={seed}");
                assert!(f.residual < 1e-14, "n={N} seed={seed}: residual {:e}", f.residual);
                // The certified bound is an upper bound of the radius the dynamic crate reports.
                assert!(f.spectral_radius >= d.spectral_radius * (1.0 - 1e-12) && f.spectral_radius < 1.0);
                let rho = spectral_radius(&(a - b * f.gain));
                assert!(
                    (rho - d.spectral_radius).abs() < 1e-8,
                    "n={N} seed={seed}: {rho} vs {}",
                    d.spectral_radius
                );
                // f32 on the same problem, to f32's accuracy.
                let (af, bf) = (a.cast::<f32>(), b.cast::<f32>());
                let f32sol = dare(&af, &bf, &q.cast(), &r.cast(), None, &DareOptions::default()).unwrap();
                assert!(rel_diff(&f32sol.x.cast::<f64>(), &d.x) < 1e-4, "n={N} seed={seed} f32");
            }
            (Err(_), Err(_)) => {}
            (f, d) => panic!("n={N} seed={seed}: fixed {:?} vs dynamic {:?}", f.err(), d.err()),
        }
    }
}

#[test]
fn random_lqr_problems_agree_with_the_dynamic_crate() {
    agrees_with_dynamic::<2, 1>(0..200);
    agrees_with_dynamic::<4, 2>(0..200);
    agrees_with_dynamic::<8, 4>(0..100);
}

#[test]
fn cross_term_agrees_with_the_dynamic_crate() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (a, b) = problem::<4, 2>(3);
    let s: SMatrix<f64, 4, 2> = uniform(&mut rng, 0.3);
    let c: SMatrix<f64, 4, 4> = uniform(&mut rng, 1.0);
    let q = c.transpose() * c + SMatrix::identity();
    let r = SMatrix::<f64, 2, 2>::new(2.0, 0.3, 0.3, 1.0);
    let f = dare(&a, &b, &q, &r, Some(&s), &DareOptions::default()).unwrap();
    let d = dynamic(&a, &b, &q, &r, Some(&s), &riccati::DareOptions::default()).unwrap();
    assert!(rel_diff(&f.x, &d.x) < 1e-12, "{:e}", rel_diff(&f.x, &d.x));
}

#[test]
fn unstabilizable_problems_are_refused() {
    // The unstable mode 2 is not reachable from the input.
    let a = SMatrix::<f64, 2, 2>::new(2.0, 0.0, 0.0, 0.5);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    let (q, r) = (SMatrix::<f64, 2, 2>::identity(), SMatrix::<f64, 1, 1>::identity());
    assert!(dynamic(&a, &b, &q, &r, None, &riccati::DareOptions::default()).is_err());
    let e = dare(&a, &b, &q, &r, None, &DareOptions::default()).unwrap_err();
    assert!(matches!(e, Error::NoStabilizingSolution { .. }), "{e}");
    // A mode on the unit circle that neither Q sees nor B reaches: X exists, no stabilizing one.
    let a = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 0.5);
    let q = SMatrix::<f64, 2, 2>::new(0.0, 0.0, 0.0, 1.0);
    assert!(dare(&a, &b, &q, &r, None, &DareOptions::default()).is_err());
    assert!(dare(
        &a.cast::<f32>(),
        &b.cast(),
        &q.cast(),
        &r.cast(),
        None,
        &DareOptions::default()
    )
    .is_err());
}

#[test]
fn singular_r_and_bad_data_are_refused_with_typed_errors() {
    let a = SMatrix::<f64, 2, 2>::new(1.1, 0.2, 0.0, 0.9);
    let b = SMatrix::<f64, 2, 2>::identity();
    let q = SMatrix::<f64, 2, 2>::identity();
    let r = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 0.0);
    let e = dare(&a, &b, &q, &r, None, &DareOptions::default()).unwrap_err();
    assert!(matches!(e, Error::NoStabilizingSolution { reason, .. } if reason.contains("R invertible")));
    let mut bad = a;
    bad[(1, 0)] = f64::NAN;
    let e = dare(&bad, &b, &q, &SMatrix::identity(), None, &DareOptions::default()).unwrap_err();
    assert_eq!(
        e,
        Error::NotFinite {
            name: "A",
            row: 1,
            col: 0
        }
    );
    let asym = SMatrix::<f64, 2, 2>::new(1.0, 0.5, 0.0, 1.0);
    let e = dare(&a, &b, &asym, &SMatrix::identity(), None, &DareOptions::default()).unwrap_err();
    assert!(matches!(e, Error::NotSymmetric { name: "Q", .. }));
    assert!(e.to_string().contains("must be symmetric"));
}

/// The same problem with its second input in other units, `u_2 = c v_2`: `B -> B E`,
/// `R -> E R E`, `E = diag(1, c)`. With `R = I` that makes `R = diag(1, c^2)`, whose pivot ratio
/// `c^2` is below `1e4 eps` (the ratio under which doubling counts `R` as singular) for
/// `c = 3e6` in f64 and `c = 1e-2` in f32: both were refused as "R (nearly) singular". Solved
/// now as in the common units: `X` unchanged and `E K` the gain in those units, against the
/// dynamic crate's ordered QZ on the unscaled problem (f32 to its accuracy). A truly singular
/// `R` stays refused (`singular_r_and_bad_data_are_refused_with_typed_errors`).
#[test]
fn inputs_in_different_units_are_solved_as_in_common_units() {
    let (a, b) = problem::<4, 2>(5);
    let (q, eye) = (SMatrix::<f64, 4, 4>::identity(), SMatrix::<f64, 2, 2>::identity());
    let mut qz = riccati::DareOptions::default();
    qz.method = riccati::Method::OrderedQz;
    let d = dynamic(&a, &b, &q, &eye, None, &qz).unwrap();
    for (c, tol) in [(3e6, 1e-12), (1e-2, 1e-4)] {
        let e = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, c);
        let (be, r) = (b * e, e * eye * e);
        let (x, gain) = if c > 1.0 {
            let f = dare(&a, &be, &q, &r, None, &DareOptions::default()).unwrap();
            (f.x, f.gain)
        } else {
            let f = dare(
                &a.cast(),
                &be.cast(),
                &q.cast(),
                &r.cast::<f32>(),
                None,
                &DareOptions::default(),
            )
            .unwrap();
            (f.x.cast::<f64>(), f.gain.cast::<f64>())
        };
        same_in_common_units(&format!("c = {c:e}"), &e, (&x, &gain), &d, tol);
    }
}

/// `X` of the problem in other input units equal to the reference's, and `E K` its gain.
fn same_in_common_units<const N: usize, const M: usize>(
    what: &str,
    e: &SMatrix<f64, M, M>,
    (x, gain): (&SMatrix<f64, N, N>, &SMatrix<f64, M, N>),
    reference: &riccati::DareSolution,
    tol: f64,
) {
    let dx = rel_diff(x, &reference.x);
    assert!(dx <= tol, "{what}, E = {:?}: X off by {dx:e}", e.diagonal());
    let dk = rel_diff(&(e * gain), &reference.gain);
    assert!(dk <= tol, "{what}, E = {:?}: E K off by {dk:e}", e.diagonal());
}

/// The property behind the input scaling, on 200 seeded problems (n = 3, m = 2, `R = I`): the
/// inputs in random units `c_i = 10^U(-7, 7)` (`B E`, `E R E`) leave `X` unchanged and give `E K`
/// the gain in the common units, for this crate's `dare` and for `riccati::dare` (whose fast
/// path takes this crate's candidate), each against ordered QZ on the problem in common units.
#[test]
fn every_choice_of_input_units_gives_the_same_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut qz = riccati::DareOptions::default();
    qz.method = riccati::Method::OrderedQz;
    let (q, eye) = (SMatrix::<f64, 3, 3>::identity(), SMatrix::<f64, 2, 2>::identity());
    let mut checked = 0;
    for seed in 0..200 {
        let (a, b) = problem::<3, 2>(1000 + seed);
        let Ok(d) = dynamic(&a, &b, &q, &eye, None, &qz) else {
            continue;
        };
        let e = SMatrix::<f64, 2, 2>::from_diagonal(&nalgebra::Vector2::from_fn(|_, _| {
            10f64.powf(rng.gen_range(-7.0..7.0))
        }));
        let (be, r) = (b * e, e * eye * e);
        let fixed = dare(&a, &be, &q, &r, None, &DareOptions::default()).unwrap();
        let dyn_default = riccati::dare(
            to_faer(&a).as_ref(),
            to_faer(&be).as_ref(),
            to_faer(&q).as_ref(),
            to_faer(&r).as_ref(),
            None,
            &riccati::DareOptions::default(),
        )
        .unwrap();
        let dyn_x = SMatrix::<f64, 3, 3>::from_fn(|i, j| dyn_default.x[(i, j)]);
        let dyn_gain = SMatrix::<f64, 2, 3>::from_fn(|i, j| dyn_default.gain[(i, j)]);
        // `B E` rounds once per entry; the solutions' condition numbers here are modest.
        let tol = 1e-10;
        for (what, x, gain) in [
            ("riccati_fixed", fixed.x, fixed.gain),
            ("riccati::dare", dyn_x, dyn_gain),
        ] {
            same_in_common_units(&format!("{what}, seed {seed}"), &e, (&x, &gain), &d, tol);
        }
        checked += 1;
    }
    // The reference skips problems without a stabilizing solution; nearly all have one.
    assert!(checked >= 190, "only {checked} of 200 problems checked");
}

#[test]
fn scaled_data_are_solved_as_data_of_order_one() {
    let (a, b) = problem::<4, 2>(11);
    let (q, r) = (SMatrix::<f64, 4, 4>::identity(), SMatrix::<f64, 2, 2>::identity());
    let base = dare(&a, &b, &q, &r, None, &DareOptions::default()).unwrap();
    for scale in [1e-200, 1e200] {
        let s = dare(&a, &b, &(q * scale), &(r * scale), None, &DareOptions::default()).unwrap();
        assert!(((s.x / scale) - base.x).norm() <= 1e-13 * base.x.norm());
    }
}

/// The game `X = Q + A'XA - ...` with `R = blkdiag(-gamma^2, 1)`: the fixed path, the
/// dynamic crate and Lemma 1 on the same data.
#[test]
fn games_agree_with_the_dynamic_crate_and_refuse_low_levels() {
    let (a, b) = problem::<4, 2>(5);
    let q = SMatrix::<f64, 4, 4>::identity();
    let b1 = SMatrix::<f64, 4, 1>::from_fn(|i, _| b[(i, 0)]);
    let b2 = SMatrix::<f64, 4, 1>::from_fn(|i, _| b[(i, 1)]);
    let one = SMatrix::<f64, 1, 1>::identity();
    let mut refused = 0;
    for gamma in [0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 100.0] {
        let r = SMatrix::<f64, 2, 2>::new(-gamma * gamma, 0.0, 0.0, 1.0);
        let f = dare(&a, &b, &q, &r, None, &DareOptions::game(1));
        let d = dynamic(&a, &b, &q, &r, None, &riccati::DareOptions::game(1));
        let l = lemma1::<f64, 4, 1, 1, 2, 4>(&a, &q, &b1, &b2, &q, &one, gamma);
        match (f, d, l) {
            (Ok(f), Ok(d), Ok(l)) => {
                assert!(
                    rel_diff(&f.x, &d.x) < 1e-10,
                    "gamma={gamma}: {:e}",
                    rel_diff(&f.x, &d.x)
                );
                assert_eq!(l.p, f.x);
                assert_eq!(l.e[(0, 1)], -f.gain[(0, 1)]);
                assert_eq!(l.f[(0, 2)], -f.gain[(1, 2)]);
                // M = P + P B1 (gamma^2 - B1'PB1)^-1 B1'P, cost tr(B0'MB0) with B0 = I.
                let pb1 = to_faer(&(f.x * b1));
                let phi = gamma * gamma - (b1.transpose() * f.x * b1)[(0, 0)];
                let m = to_faer(&f.x) + &pb1 * pb1.transpose() * faer::Scale(1.0 / phi);
                let cost: f64 = (0..4).map(|i| m[(i, i)]).sum();
                assert!((l.cost - cost).abs() < 1e-12 * cost, "gamma={gamma}");
            }
            (Err(_), Err(_), Err(_)) => refused += 1,
            (f, d, l) => panic!(
                "gamma={gamma}: fixed {:?}, dynamic {:?}, lemma1 {:?}",
                f.err(),
                d.err(),
                l.err()
            ),
        }
    }
    assert!(
        (1..7).contains(&refused),
        "the level sweep must cross the admissibility boundary ({refused})"
    );
}

#[test]
fn an_inadmissible_stabilizing_solution_is_reported_as_such() {
    // Scalar game x = 1 + a^2 x - ... with a maximizer whose block of R + B'XB is positive:
    // R = -gamma^2 with tiny gamma and the maximizer alone: the equation solves (the "maximizer"
    // behaves as a minimizer with negative cost) but the saddle-point test must fail.
    let a = SMatrix::<f64, 1, 1>::new(0.5);
    let b = SMatrix::<f64, 1, 1>::new(1.0);
    let q = SMatrix::<f64, 1, 1>::new(1.0);
    let r = SMatrix::<f64, 1, 1>::new(-0.01);
    let f = dare(&a, &b, &q, &r, None, &DareOptions::game(1));
    let d = dynamic(&a, &b, &q, &r, None, &riccati::DareOptions::game(1));
    let (Err(f), Err(d)) = (f, d) else {
        panic!("both must refuse")
    };
    assert!(matches!(d, riccati::Error::NotAdmissible { .. }), "dynamic: {d}");
    let Error::NotAdmissible { max_eig_maximizer, .. } = f else {
        panic!("fixed: {f}")
    };
    let riccati::Error::NotAdmissible {
        max_eig_maximizer: dmax,
        ..
    } = d
    else {
        unreachable!()
    };
    assert!(
        (max_eig_maximizer - dmax).abs() < 1e-12 * dmax.abs(),
        "{max_eig_maximizer} vs {dmax}"
    );
}

#[test]
fn stein_agrees_with_dlyap_and_refuses_unstable_a() {
    for seed in 0..50 {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        let a: SMatrix<f64, 4, 4> = uniform(&mut rng, 0.45);
        let c: SMatrix<f64, 4, 4> = uniform(&mut rng, 1.0);
        let w = c * c.transpose();
        let f = stein(&a, &w);
        let d = riccati::dlyap(to_faer(&a).as_ref(), to_faer(&w).as_ref());
        match (f, d) {
            (Ok(f), Ok(d)) => assert!(rel_diff(&f.x, &d.x) < 1e-12, "seed {seed}"),
            (Err(_), Err(_)) => {}
            (f, d) => panic!("seed {seed}: {:?} vs {:?}", f.err(), d.err()),
        }
    }
    let a = SMatrix::<f64, 2, 2>::new(1.0, 1.0, 0.0, 0.5);
    assert!(matches!(stein(&a, &SMatrix::identity()), Err(Error::NotStable { .. })));
}

#[test]
fn certificate_is_independent_of_scaling_and_refuses_the_circle() {
    let m = SMatrix::<f64, 3, 3>::new(0.9, 0.5, 0.0, -0.3, 0.8, 0.2, 0.1, 0.0, 0.7);
    let d = SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(1e-7, 1.0, 1e9));
    let dinv = SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(1e7, 1.0, 1e-9));
    let scaled = dinv * m * d;
    // Balancing is not unique: the same similarity class may balance to different matrices
    // (the dynamic crate's certificate of `scaled` has a 12x larger ||P|| than that of `m`).
    // What must hold: both are certified, the bound is above the true radius, and ||P||_F is
    // within sqrt(n) of the dynamic crate's ||P||_2 on the same matrix.
    let rho = riccati::stability::spectral_radius(to_faer(&m).as_ref()).unwrap();
    for x in [m, scaled] {
        let c = certify("M", &x).unwrap();
        let dc = riccati::stability::certify("M", to_faer(&x).as_ref()).unwrap();
        let p2 = dc.lyapunov_norm.unwrap();
        assert!(c.spectral_radius < 1.0 && c.spectral_radius >= rho, "{c:?}");
        let pn = c.lyapunov_norm.expect("certify's proof has its P");
        assert!(
            pn >= p2 * (1.0 - 1e-9) && pn <= 3f64.sqrt() * p2 * (1.0 + 1e-9),
            "{c:?} {dc:?}"
        );
    }
    // A Jordan block on the circle, and one just outside.
    for lambda in [1.0, 1.0 + 1e-12, -1.0] {
        let j = SMatrix::<f64, 2, 2>::new(lambda, 1.0, 0.0, lambda);
        assert!(certify("J", &j).is_err(), "{lambda}");
        assert!(certify("J", &j.cast::<f32>()).is_err(), "{lambda}");
    }
    // Gelfand's formula against the dynamic crate's eigenvalues.
    assert!((spectral_radius(&m) - rho).abs() < 1e-9);
}

#[test]
fn the_crate_is_no_std_without_alloc() {
    let lib = include_str!("../src/lib.rs");
    assert!(lib.lines().any(|l| l.trim() == "#![no_std]"));
    for file in [
        include_str!("../src/lib.rs"),
        include_str!("../src/dare.rs"),
        include_str!("../src/stein.rs"),
        include_str!("../src/linalg.rs"),
        include_str!("../src/game.rs"),
        include_str!("../src/error.rs"),
    ] {
        assert!(!file.contains("extern crate alloc") && !file.contains("extern crate std"));
    }
}

/// `max |lambda_i|` of faer's general eigenvalue solver, what the dynamic crate reports.
fn faer_radius<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    let eig = to_faer(m).eigenvalues().unwrap();
    eig.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

fn eigenvalue_radius_agrees_with_faer<const N: usize>(seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // A diagonal similarity spanning 1e-6 to 1e6, which leaves the spectrum unchanged.
    let d: [f64; N] = core::array::from_fn(|i| 10f64.powi(6 - (12 * i as i32) / (N as i32 - 1).max(1)));
    for trial in 0..200 {
        let m: SMatrix<f64, N, N> = uniform(&mut rng, 1.0);
        let scaled = SMatrix::from_fn(|i, j| m[(i, j)] * d[j] / d[i]);
        // The reference is faer on the well-scaled `m`: on `scaled` (unbalanced) faer's radius
        // was seen 6e-9 from the one numpy and 50-digit mpmath agree on (N = 3, trial 3).
        let want = faer_radius(&m);
        for (what, m) in [("random", m), ("badly scaled", scaled)] {
            let got = riccati_fixed::eigenvalue_radius(&m).unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1e-300),
                "N = {N}, trial {trial}, {what}: {got} against faer's {want}"
            );
        }
    }
}

#[test]
fn eigenvalue_radius_agrees_with_faer_on_random_matrices_of_every_size() {
    eigenvalue_radius_agrees_with_faer::<1>(1);
    eigenvalue_radius_agrees_with_faer::<2>(2);
    eigenvalue_radius_agrees_with_faer::<3>(3);
    eigenvalue_radius_agrees_with_faer::<4>(4);
    eigenvalue_radius_agrees_with_faer::<5>(5);
    eigenvalue_radius_agrees_with_faer::<6>(6);
    eigenvalue_radius_agrees_with_faer::<7>(7);
    eigenvalue_radius_agrees_with_faer::<8>(8);
}

#[test]
fn eigenvalue_radius_of_known_spectra() {
    use riccati_fixed::eigenvalue_radius;
    // The companion matrix of (z - 0.9)(z + 0.5)(z - 0.2)(z^2 + 0.49) (roots 0.9, -0.5, 0.2,
    // +-0.7i): rho = 0.9.
    let c = [-0.6, 0.12, -0.204, -0.1813, 0.0441];
    let companion = SMatrix::<f64, 5, 5>::from_fn(|i, j| {
        if i == 0 {
            -c[j]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    assert!((eigenvalue_radius(&companion).unwrap() - 0.9).abs() < 1e-13);
    // Triangular (the permutation-isolated case of the dynamic balancing), zero, identity.
    let tri = SMatrix::<f64, 4, 4>::from_fn(|i, j| if j >= i { (i + 2 * j) as f64 * 0.1 - 0.3 } else { 0.0 });
    let diag_max = (0..4).map(|i| tri[(i, i)].abs()).fold(0.0, f64::max);
    assert!((eigenvalue_radius(&tri).unwrap() - diag_max).abs() < 1e-15);
    assert_eq!(eigenvalue_radius(&SMatrix::<f64, 6, 6>::zeros()), Some(0.0));
    assert_eq!(eigenvalue_radius(&SMatrix::<f64, 8, 8>::identity()), Some(1.0));
    // A rotation block of radius 0.99 in an orthogonal basis of 8 states: complex pair found.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut d = SMatrix::<f64, 8, 8>::from_diagonal(&nalgebra::SVector::from_fn(|i, _| 0.1 * i as f64 - 0.3));
    let (co, si) = (0.99 * 1.1f64.cos(), 0.99 * 1.1f64.sin());
    (d[(6, 6)], d[(6, 7)], d[(7, 6)], d[(7, 7)]) = (co, -si, si, co);
    let q = uniform::<8, 8>(&mut rng, 1.0).qr().q();
    let m = q * d * q.transpose();
    assert!((eigenvalue_radius(&m).unwrap() - 0.99).abs() < 1e-14);
    // The same matrix in units far from one (power-of-two factors, so the spectrum scales
    // exactly): `None` for each of these before the radius was computed in units of the
    // largest entry (the shifts' products of two entries overflowed or underflowed); f32's
    // range ends sooner.
    for e in [-1000, -1018, 1000, 1020] {
        let f = 2f64.powi(e);
        let got = eigenvalue_radius(&(m * f)).unwrap();
        assert!((got / f - 0.99).abs() < 1e-13, "2^{e}: {got:e}");
    }
    for e in [-70, 70] {
        let f = 2f32.powi(e);
        let got = eigenvalue_radius(&(m.cast::<f32>() * f)).unwrap();
        assert!((got / f - 0.99).abs() < 1e-5, "f32 2^{e}: {got:e}");
    }
    // A Jordan block of 0.5: the eigenvalue is ill-conditioned, found within eps^(1/3).
    let jordan = SMatrix::<f64, 3, 3>::new(0.5, 1.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.5);
    let mj = q.fixed_view::<3, 3>(0, 0).into_owned();
    let mj = mj.qr().q();
    let similar = mj * jordan * mj.transpose();
    assert!((eigenvalue_radius(&similar).unwrap() - 0.5).abs() < 1e-4);
    // Not finite: no radius.
    let mut bad = SMatrix::<f64, 3, 3>::identity();
    bad[(1, 2)] = f64::NAN;
    assert_eq!(eigenvalue_radius(&bad), None);
}

fn column_major(m: faer::MatRef<'_, f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}

/// The slice form at orders no `SMatrix` path compiles (the dynamic crate's general path runs
/// it up to order 96): against faer's eigenvalues on random matrices, on a spectrum known in
/// closed form (eigenvalues `0.9 cos(2 pi k / n) +- ...` of a rotation-block diagonal in a
/// random orthogonal basis), and the refusals.
#[test]
fn eigenvalue_radius_in_place_agrees_with_faer_at_run_time_orders() {
    use riccati_fixed::eigenvalue_radius_in_place as radius;
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for n in [1usize, 2, 3, 9, 16, 23, 40, 64, 96] {
        for trial in 0..(400 / n).max(3) {
            let m = Mat::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0) / (n as f64).sqrt());
            let want = m.eigenvalues().unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max);
            let mut h = column_major(m.as_ref());
            let got = radius(&mut h, n).unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "n = {n}, trial {trial}: {got} against faer's {want}"
            );
        }
        // Rotation blocks of radii 0.3 ... 0.9 (the largest last), in an orthogonal basis.
        let mut d = Mat::<f64>::zeros(n, n);
        for k in (0..n).step_by(2) {
            let (r, t) = (0.3 + 0.6 * (k + 2).min(n) as f64 / n as f64, 0.4 + k as f64);
            if k + 1 < n {
                (d[(k, k)], d[(k, k + 1)], d[(k + 1, k)], d[(k + 1, k + 1)]) =
                    (r * t.cos(), -r * t.sin(), r * t.sin(), r * t.cos());
            } else {
                d[(k, k)] = -r;
            }
        }
        let q = Mat::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0)).qr().compute_Q();
        let m = &q * &d * q.transpose();
        let mut h = column_major(m.as_ref());
        let got = radius(&mut h, n).unwrap();
        assert!((got - 0.9).abs() < 1e-13, "n = {n}: rotation blocks, {got}");
    }
    assert_eq!(radius(&mut [0.5f64; 6], 2), None, "6 entries are no 2 x 2 matrix");
    assert_eq!(radius(&mut [0.5, f64::NAN, 0.0, 1.0], 2), None);
    assert_eq!(radius::<f64>(&mut [], 0), Some(0.0));
}

/// `dare_candidate` is `dare`'s doubling without its tests: the same `X`, bit for bit, and the
/// same step count where `dare` accepts, and the same typed error for bad data.
#[test]
fn the_candidate_is_the_solution_before_its_tests() {
    use riccati_fixed::dare_candidate;
    for seed in 0..50 {
        let (a, b) = problem::<4, 2>(seed);
        let (q, r) = (SMatrix::<f64, 4, 4>::identity(), SMatrix::<f64, 2, 2>::identity());
        let opts = DareOptions::default();
        let sol = dare(&a, &b, &q, &r, None, &opts).unwrap();
        let cand = dare_candidate(&a, &b, &q, &r, None, &opts).unwrap();
        assert_eq!((cand.x, cand.iterations), (sol.x, sol.iterations), "seed {seed}");
    }
    // A bad argument is the same typed error.
    let one = SMatrix::<f64, 1, 1>::new(1.0);
    let nan = SMatrix::<f64, 1, 1>::new(f64::NAN);
    let err = dare_candidate(&nan, &one, &one, &one, None, &DareOptions::default()).unwrap_err();
    assert!(matches!(err, Error::NotFinite { name: "A", .. }), "{err:?}");
}
