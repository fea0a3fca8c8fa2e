"""trbvh: fast construction of high-quality BVHs for ray tracing, after Karras & Aila, "Fast Parallel
Construction of High-Quality Bounding Volume Hierarchies" (HPG 2013)."""

from . import _core, rays
from .bvh import BUILDERS, Bvh, build
from .calibration import calibrate
from .demo import demo_scene
from .hits import Hits
from .info import build_info, cuda_available
from .memory import host_memory, release_host_memory, set_host_cache_limit
from .mesh import Mesh, load_mesh
from .treelet import optimal_treelet

__version__ = "0.1.0"

__all__ = ["BUILDERS", "Bvh", "Hits", "calibrate", "Mesh", "build", "build_info", "cuda_available", "demo_scene", "host_memory", "load_mesh", "optimal_treelet", "rays", "release_host_memory", "set_host_cache_limit", "_core"]
