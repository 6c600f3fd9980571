"""furl_twin.model: pure physics (numpy/numba, no I/O, no ROS)."""
from furl_twin.model import _kernel_cache

_kernel_cache.refresh()
