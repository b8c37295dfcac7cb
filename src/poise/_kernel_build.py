"""``python -m poise._kernel_build MARKER``: the background compile of the kernels of
:data:`poise._jit.KERNEL_MODULES` (see :mod:`poise._jit`); leaves ``MARKER`` when done."""

import sys

from ._jit import background_main, load_all

if __name__ == "__main__":
    sys.exit(background_main(sys.argv[1] if len(sys.argv) > 1 else None, load_all))
