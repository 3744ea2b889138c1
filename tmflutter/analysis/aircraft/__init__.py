"""The aircraft in modal coordinates: stick-model finite elements, doublet-lattice forces, the
builder from a parameter file and the p-k flutter sweep with the propellers."""
