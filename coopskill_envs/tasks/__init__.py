"""One module per task; each module docstring is that task's env card."""
