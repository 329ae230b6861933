"""Vehicle plant: parameters, 10-DOF model assembly, excitations, integrator and the plant node."""
