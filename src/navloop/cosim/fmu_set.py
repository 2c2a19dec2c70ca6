"""One unpacked set of a package's FMUs, shared read-only by many runs (a campaign's processes).

A fresh process per run keeps runs apart (navloop.cosim.isolation), but unpacking five FMUs,
validating their model descriptions and deleting the files again cost each run about a quarter
of a CPU second - a fifth of a short run.  An `UnpackedFmus` is made once, by the campaign's
parent: each FMU of the package is unpacked through the same safe path as always
(`navloop.cosim.fmu.unpack_fmu`: zip-slip, XXE, size limits, validated description), keyed
by the SHA-256 of its archive.  The object (folders and parsed model descriptions) is passed
to every run, whose `CoSimulation` then loads the binaries from those folders instead of
unpacking its own copy - only when the run's package holds byte-identical archives (checked
by hash in the run), else it unpacks as usual.  No run writes into the folders: the FMUs'
binaries and resources are only read, each process loads its own copy of the binaries, so a
crash of one run cannot touch another's.  The one thing added, by the parent when it unpacks,
is the bytecode of the FMUs' Python sources in ``resources/`` (`compileall`, the same code the
import system would compile): a run then imports the FMU's slave module and its bundled
pythonfmu without compiling them again (it never writes the cache itself, under
``PYTHONDONTWRITEBYTECODE`` or not).
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
from pathlib import Path

from navloop.cosim.budget import ResourceBudget
from navloop.cosim.fmu import unpack_fmu

__all__ = ["UnpackedFmus", "file_sha256"]


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, hex.

    Parameters
    ----------
    path : Path
        The file (read in 1 MiB chunks).

    Returns
    -------
    str
        64 hex digits.
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _compile_resources(resources: Path) -> None:
    """Write the bytecode of the Python sources under `resources` (module docstring); a source
    that does not compile is left to the run's import, which reports it as before."""
    import compileall

    if resources.is_dir():
        compileall.compile_dir(str(resources), quiet=2, workers=1)


class UnpackedFmus:
    """FMU archives unpacked once into `directory`, looked up by the SHA-256 of the archive.

    Parameters
    ----------
    directory : str or pathlib.Path, optional
        Where to unpack (a fresh temporary folder by default; `cleanup` removes it).

    Notes
    -----
    Picklable: runs in other processes receive the folders and the parsed model descriptions.
    """

    def __init__(self, directory: str | Path | None = None):
        self._own = directory is None
        self.directory = Path(tempfile.mkdtemp(prefix="navloop_fmuset_") if directory is None else directory)
        self.entries: dict[str, tuple[Path, object]] = {}  # archive sha256 -> (unpacked folder, model description)
        self.packages: dict[str, Path] = {}  # SSP archive sha256 -> unpacked folder (`add_archive`)
        self.variants: set[str] = set()  # system variants whose FMUs were added (the caller's record)

    def add(self, fmu_path: Path, where: str, budget: ResourceBudget | None = None) -> None:
        """Unpack one archive (once per content) through `unpack_fmu`.

        Raises
        ------
        navloop.errors.InputError
            What `unpack_fmu` refuses.

        Parameters
        ----------
        fmu_path : Path
            The ``.fmu`` file.
        where : str
            What error messages name.
        budget : ResourceBudget, optional
            Passed to `unpack_fmu`.
        """
        sha = file_sha256(fmu_path)
        if sha not in self.entries:
            folder = self.directory / sha[:16]
            self.entries[sha] = (folder, unpack_fmu(Path(fmu_path), folder, where, budget))
            _compile_resources(folder / "resources")

    def add_package(self, package, structures) -> None:
        """Unpack the FMU of every component of `structures` (SystemStructure objects of `package`).

        Parameters
        ----------
        package : SspPackage
            The package the components' sources are resolved in.
        structures : iterable of SystemStructure
            Its system variants to unpack for; sources that are not files are skipped (the reader reports them).
        """
        for structure in structures:
            for comp in structure.components:
                path = package.resource(comp.source)
                if path.is_file():
                    self.add(path, f"{package.path}: {comp.source}", package.budget)

    def add_archive(self, package_path: Path, budget: ResourceBudget | None = None) -> None:
        """Unpack an SSP archive once (through `navloop.cosim.ssp.safe_extract`) for
        `navloop.cosim.ssp.SspPackage(..., unpacked=self)` to read.

        Parameters
        ----------
        package_path : Path
            The ``.ssp`` file.
        budget : ResourceBudget, optional
            Its unpacking limits.

        Raises
        ------
        navloop.errors.InputError
            What `safe_extract` refuses.
        """
        from navloop.cosim.ssp import safe_extract

        sha = file_sha256(package_path)
        if sha not in self.packages:
            folder = self.directory / f"ssp-{sha[:16]}"
            safe_extract(Path(package_path), folder, budget)
            self.packages[sha] = folder

    def package_root(self, package_path: Path) -> Path | None:
        """The folder of a byte-identical SSP archive unpacked by `add_archive`, else None.

        Parameters
        ----------
        package_path : Path
            The ``.ssp`` file, matched by SHA-256 of its bytes.

        Returns
        -------
        pathlib.Path or None
        """
        if not getattr(self, "packages", None):
            return None
        hit = self.packages.get(file_sha256(package_path))
        return hit if hit is not None and hit.is_dir() else None

    def lookup(self, fmu_path: Path):
        """The unpacked folder and model description of a byte-identical archive, else None.

        Returns
        -------
        (pathlib.Path, fmpy.model_description.ModelDescription) or None

        Parameters
        ----------
        fmu_path : Path
            The ``.fmu`` file, matched by SHA-256 of its bytes.
        """
        if not self.entries:
            return None
        hit = self.entries.get(file_sha256(fmu_path))
        return hit if hit is not None and hit[0].is_dir() else None

    def cleanup(self) -> None:
        """Remove the unpacked files (only a folder this object created)."""
        if self._own:
            shutil.rmtree(self.directory, ignore_errors=True)
        self.entries = {}
        self.packages = {}
