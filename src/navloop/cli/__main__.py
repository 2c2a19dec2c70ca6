"""`python -m navloop.cli ...` is the `navloop` command."""
from navloop.cli.main import entry

entry()
