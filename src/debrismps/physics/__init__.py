"""The fluid's own physics in the step: collisions, the equation of state, the pressure
gradient. The constitutive laws are ``rheology``, the discrete operators ``operators``."""
