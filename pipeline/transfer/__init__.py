"""Transfer between arenas and the partial order over environments it gives."""
