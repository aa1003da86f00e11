import os

# Keep the two cores for the test processes themselves; torch's default spawns one thread per core.
os.environ.setdefault("OMP_NUM_THREADS", "1")
