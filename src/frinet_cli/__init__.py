"""frinet: 3D indoor scans to vector floorplans with FRI-Net (room-wise implicit functions)."""

__version__ = "0.1.0"
