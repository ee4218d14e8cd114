"""Model, errors, BLAS threads: what every layer shares."""
