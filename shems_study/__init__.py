"""Studies: many cases of the plant under damping laws, vectorized (see :mod:`shems_study.engine`)."""
