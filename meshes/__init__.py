"""gmsh-generated axisymmetric meshes for the continuum model, cached by their parameters."""
