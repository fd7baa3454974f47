"""Reproductions of the thesis experiments (one module per chapter)."""
