"""Three-phase FRI-Net training: schedule as data, checkpoints, validation metrics, DDP."""
