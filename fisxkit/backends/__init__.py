"""Backends: where and in what order the fused kernels run. They never change the physics."""
