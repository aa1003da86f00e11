"""Open3D, imported in one place: a missing system library becomes a one-line error that names it.

open3d-cpu's compiled module links system libraries that headless machines often lack; Python then
reports only ``ImportError: libusb-1.0.so.0: cannot open shared object file``. The Debian package of
each is the one ``scripts/install.sh`` installs.
"""

from __future__ import annotations

import re

from frinet_cli.errors import FrinetError

DEBIAN_PACKAGES = {
    "libusb-1.0.so.0": "libusb-1.0-0",
    "libGL.so.1": "libgl1",
    "libEGL.so.1": "libegl1",
    "libX11.so.6": "libx11-6",
    "libgomp.so.1": "libgomp1",
}


def load_open3d():
    """The ``open3d`` module, quiet below errors; a :class:`FrinetError` when it cannot be imported."""
    try:
        import open3d
    except ImportError as exc:  # OSError from the dynamic loader arrives as ImportError
        raise FrinetError(missing_library_reason(str(exc))) from None
    open3d.utility.set_verbosity_level(open3d.utility.VerbosityLevel.Error)
    return open3d


def missing_library_reason(message: str) -> str:
    """What to do about an ``ImportError`` of open3d, from its message."""
    found = re.search(r"(lib[\w.+-]*\.so(?:\.\d+)*)", message)
    if found is None:
        return f"open3d cannot be imported ({message.strip()[:120]}); reinstall it: pip install open3d-cpu"
    library = found.group(1)
    package = DEBIAN_PACKAGES.get(library)
    if package is None:
        return f"open3d needs the system library {library}, which is missing; install the package that provides it"
    return (
        f"open3d needs the system library {library}, which is missing: "
        f"sudo apt-get install {package} (Debian/Ubuntu), or run scripts/install.sh"
    )
