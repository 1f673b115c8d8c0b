"""The contact lattice as an elastic solid: its moduli from the lattice sum, the pre-compressed
Hertz lattice, its anisotropic stiffness, Lekhnitskii's hole and the anisotropic glide force."""
