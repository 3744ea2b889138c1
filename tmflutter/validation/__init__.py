"""Independent checks of the chain: the propeller in the time domain on the pylon, the matrix
pencil that reads its transient, and the finite-element beam behind the blade stiffness."""
