"""Embree's own BVH builders, timed on a mesh: the reference build times of the issues' targets.

embreex exposes only Embree's default scene (its high-quality build), so this module calls the Embree 4 library that
embreex ships through ctypes to pick the build quality:
  "morton"  RTC_BUILD_QUALITY_LOW with RTC_SCENE_FLAG_DYNAMIC, Embree's Morton-code builder, its fastest;
  "binned"  RTC_BUILD_QUALITY_MEDIUM, its binned SAH builder (the default of rtcNewScene);
  "sbvh"    RTC_BUILD_QUALITY_HIGH, binned SAH with spatial splits (what embreex's scene builds).
The time is that of rtcCommitScene, which builds the BVH, with a device limited to the given number of threads.
"""

from __future__ import annotations

import ctypes
import glob
import os
import statistics
import time

import numpy as np

QUALITIES = {"morton": (0, 1), "binned": (1, 0), "sbvh": (2, 0)}  # (RTCBuildQuality, RTCSceneFlags)
_GEOMETRY_TRIANGLE, _BUFFER_INDEX, _BUFFER_VERTEX = 0, 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003


def _library():
    try:
        import embreex
    except ImportError:
        return None
    found = glob.glob(os.path.join(os.path.dirname(embreex.__file__), os.pardir, "embreex.libs", "libembree4*.so*"))
    if not found:
        return None
    lib = ctypes.CDLL(found[0])
    p, u, i, s = ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_size_t
    signatures = {
        "rtcNewDevice": (p, [ctypes.c_char_p]), "rtcReleaseDevice": (None, [p]), "rtcGetDeviceError": (i, [p]),
        "rtcNewScene": (p, [p]), "rtcSetSceneBuildQuality": (None, [p, i]), "rtcSetSceneFlags": (None, [p, i]),
        "rtcNewGeometry": (p, [p, i]), "rtcSetGeometryBuildQuality": (None, [p, i]),
        "rtcSetSharedGeometryBuffer": (None, [p, i, u, i, p, s, s, s]), "rtcCommitGeometry": (None, [p]),
        "rtcAttachGeometry": (u, [p, p]), "rtcReleaseGeometry": (None, [p]), "rtcCommitScene": (None, [p]),
        "rtcReleaseScene": (None, [p]),
    }
    for name, (restype, argtypes) in signatures.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
    return lib


_LIB = _library()


def available() -> bool:
    return _LIB is not None


def embree_build_ms(vertices: np.ndarray, faces: np.ndarray, quality: str, threads: int = 2,
                    repeats: int = 5) -> float | None:
    """Median ms of `repeats` Embree builds of one quality after a warm-up build; None without embreex."""
    if _LIB is None:
        return None
    build_quality, scene_flags = QUALITIES[quality]
    # Embree reads vertices with 16-byte loads: one row of padding past the last vertex.
    padded = np.zeros((len(vertices) + 1, 3), np.float32)
    padded[:-1] = vertices
    index = np.ascontiguousarray(faces, np.uint32)
    device = _LIB.rtcNewDevice(f"threads={threads}".encode())
    try:
        def build() -> float:
            scene = _LIB.rtcNewScene(device)
            _LIB.rtcSetSceneBuildQuality(scene, build_quality)
            _LIB.rtcSetSceneFlags(scene, scene_flags)
            geometry = _LIB.rtcNewGeometry(device, _GEOMETRY_TRIANGLE)
            _LIB.rtcSetSharedGeometryBuffer(geometry, _BUFFER_VERTEX, 0, _FORMAT_FLOAT3, padded.ctypes.data, 0, 12,
                                            len(vertices))
            _LIB.rtcSetSharedGeometryBuffer(geometry, _BUFFER_INDEX, 0, _FORMAT_UINT3, index.ctypes.data, 0, 12,
                                            len(index))
            _LIB.rtcSetGeometryBuildQuality(geometry, build_quality)
            _LIB.rtcCommitGeometry(geometry)
            _LIB.rtcAttachGeometry(scene, geometry)
            _LIB.rtcReleaseGeometry(geometry)
            start = time.perf_counter()
            _LIB.rtcCommitScene(scene)
            elapsed = (time.perf_counter() - start) * 1e3
            _LIB.rtcReleaseScene(scene)
            error = _LIB.rtcGetDeviceError(device)
            if error:
                raise RuntimeError(f"Embree {quality} build failed with error {error}")
            return elapsed

        build()
        return statistics.median(build() for _ in range(repeats))
    finally:
        _LIB.rtcReleaseDevice(device)
