"""What the commands compute: check, robustness, generate, config, batch."""
