"""Independent pure numpy/scipy reference implementation of the adversarially robust
control algorithms (see ``numpy_ref``), used by pytest to check the Rust core."""
