"""Results as text, CI formats and pictures."""
