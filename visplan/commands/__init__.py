"""Subcommands of the ``visplan`` command line, one module each."""
