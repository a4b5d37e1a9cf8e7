"""Thin typer CLIs, one per DVC stage: read params, call ``pipeline``, write outputs."""
