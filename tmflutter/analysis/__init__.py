"""Analysis of identified transfer matrices: the p-k core, the simplified pylon model and the
aircraft (its builder, finite elements, doublet lattice and flutter sweep)."""
