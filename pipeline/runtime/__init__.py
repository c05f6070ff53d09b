"""A stage job's life: config schemas, checked inputs, staging and tracking, sweep summaries."""
