"""The ``hydrorig`` command line (typer), one module per command group."""
