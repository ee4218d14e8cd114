"""Reading and writing specs: strict YAML, the spec loader, spec writers."""
