"""What the kernel unit tests share: an FMU's compiled kernel built from its C source into a
temporary folder and loaded by its binding, as the FMU's adapter loads it from resources/."""
import pytest


def built_kernel(fmu_name: str, binding, folder):
    """`binding.load` of FMU `fmu_name`'s kernel compiled into `folder` (the test is skipped,
    saying why, where it cannot be built)."""
    from navloop.authoring.build_kernel import KERNELS, KernelUnavailable, compile_kernel

    source, file_name = KERNELS[fmu_name]
    assert file_name == binding.KERNEL_FILE
    try:
        compile_kernel(folder / file_name, source)
    except KernelUnavailable as exc:
        pytest.skip(f"the compiled kernel cannot be built here: {exc}")
    lib, line = binding.load(folder)
    assert lib is not None, line
    assert "compiled kernel" in line
    return lib
