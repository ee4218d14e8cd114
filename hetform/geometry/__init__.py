"""Shapes and structure: realizations, pebble games, rigidity, persistence and merge order."""
