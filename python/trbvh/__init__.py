"""trbvh: fast construction of high-quality BVHs for ray tracing, after Karras & Aila, "Fast Parallel
Construction of High-Quality Bounding Volume Hierarchies" (HPG 2013)."""

from . import _core
from .bvh import BUILDERS, Bvh, build
from .demo import demo_scene
from .mesh import Mesh, load_mesh
from .treelet import optimal_treelet

__version__ = "0.1.0"

__all__ = ["BUILDERS", "Bvh", "Mesh", "build", "demo_scene", "load_mesh", "optimal_treelet", "_core"]
