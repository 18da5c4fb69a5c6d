//! The riccati crate's integration tests, one binary with each file a module: one link of the
//! library and one instantiation of its generic code instead of ten, which was most of
//! ./test.sh's Rust build time. Run one file's tests with its module path, e.g.
//! `cargo test -p riccati --test integration dare_identities::`.

mod common;

mod cost_sensitivity;
mod dare_identities;
mod fast_path;
mod hinf;
mod hinf_damping;
mod lyap_identities;
mod near_gamma_inf;
mod properties;
mod reference_values;
mod sensitivity;
mod synthesis;
