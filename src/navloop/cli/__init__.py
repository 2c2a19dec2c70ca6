"""`navloop` command line: the entry point (`navloop.cli.main`) and one module per sub-command
(`navloop.cli.<name>`, each providing `register(subparsers)`)."""
from navloop.cli.main import build_parser, entry, main

__all__ = ["build_parser", "entry", "main"]
