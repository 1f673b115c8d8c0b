"""The isotropic elastic solid: the uniformly compressed box and Kirsch's hole in it."""
