"""`navloop` command line: the entry point (`navloop.cli.main`) and one module per sub-command
(`navloop.cli.<name>`, each providing `register(subparsers)`).

The commands run BLAS single-threaded unless the environment says otherwise: their matrices are
small (ARMA and least-squares fits of lab and flight records), and OpenBLAS's worker threads
spin for work, which on a busy 2-core machine cost 6.7x the CPU of one thread (485 against
72 CPU-s for the 100-seed coverage check of model (8)) for the same results (the model (8)
fits of seeds 2000-2003 compared: equal to the last bit)."""
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before anything imports numpy
from navloop.cli.main import build_parser, entry, main  # noqa: E402

__all__ = ["build_parser", "entry", "main"]
