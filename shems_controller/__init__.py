"""Controller: Mamdani fuzzy inference engine, the paper's rule bases, damping laws and the controller node."""
