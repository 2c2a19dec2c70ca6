"""The commands run BLAS single-threaded unless the environment already chose (navloop.cli)."""
import os
import subprocess
import sys

_PROBE = "import navloop.cli, os; print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])"


def _probe(**env_overrides):
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    env.update(env_overrides)
    return subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True,
                          check=True).stdout.split()


def test_one_blas_thread_by_default():
    assert _probe() == ["1", "1"]


def test_the_users_choice_is_kept():
    assert _probe(OPENBLAS_NUM_THREADS="4", OMP_NUM_THREADS="3") == ["4", "3"]
