"""The trainer's allocator setting: takes effect on Linux with glibc, and is harmless to repeat."""

import platform
import sys

import pytest
import torch

from frinet_cli.memory import reuse_freed_memory


@pytest.mark.skipif(not sys.platform.startswith("linux") or platform.libc_ver()[0] != "glibc",
                    reason="glibc's mallopt only")
def test_freed_memory_is_kept_and_tensors_still_allocate():
    assert reuse_freed_memory() is True
    assert reuse_freed_memory() is True  # a second call (a second Trainer in one process) changes nothing
    for _ in range(3):  # blocks larger than glibc's mmap threshold, freed and taken again
        block = torch.ones(12 * 1024 * 1024)  # 48 MB
        assert float(block[-1]) == 1.0
        del block
