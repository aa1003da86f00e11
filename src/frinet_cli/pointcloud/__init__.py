"""Scan files -> clean point clouds -> density and wall-height images with their ImageTransform.

The entry points live in :mod:`frinet_cli.pointcloud.preprocess` (``preprocess``, ``preprocess_file``,
``PreprocessConfig``, ``PreprocessResult``) and :mod:`frinet_cli.pointcloud.io` (``read_points``).
"""
