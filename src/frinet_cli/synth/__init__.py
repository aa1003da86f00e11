"""Synthetic indoor scans with exact ground truth: layouts, scans and datasets.

* :func:`frinet_cli.synth.layout.generate_layout` -- a flat (rooms, doors, windows) from a seed;
* :func:`frinet_cli.synth.scan.synthesize_scan` -- a point cloud of that flat;
* :func:`frinet_cli.synth.dataset.generate_dataset` -- a dataset in the Structured3D/COCO layout.
"""
