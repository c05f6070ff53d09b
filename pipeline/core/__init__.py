"""What every feature stands on: artefact I/O, the config tree, artefact paths, Ray."""
