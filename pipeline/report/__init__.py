"""The study's report: readers, tables and figures of the artefacts, run headlines."""
