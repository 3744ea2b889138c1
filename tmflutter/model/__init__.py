"""The MuJoCo model of the isolated propeller: strip-theory aerodynamics and its compiled kernels,
the model builder, the simulation loop, the trim and the elastic blade modes."""
