"""The shared machinery of the theory: sympy symbols, code generation, input checks, rotation
of 2x2 tensors between frames and fixed points of a scalar map."""
