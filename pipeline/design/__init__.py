"""Environment design: arena families, held-out suites, suite scores, the Optuna search."""
