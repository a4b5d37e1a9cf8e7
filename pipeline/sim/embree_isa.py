"""Embree with a chosen instruction set, through ctypes: to check that ``RayScene`` does not depend on the kernels.

embreex, which ``RayScene`` uses, creates its Embree device with no configuration, so Embree runs the widest kernels
the CPU has (AVX2 or AVX-512 on x86-64). Embree's own C API takes a configuration string, whose ``max_isa`` caps
them. ``IsaScene`` builds the same triangles on a device of its own, from the Embree library that embreex ships, with
a configuration such as ``"max_isa=sse4.2"``, and casts rays one by one with ``rtcIntersect1``: a few microseconds a
ray, for probes and tests, not for the simulator.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

#: Embree 4's RTCRayHit (rtcore_ray.h): the ray (12 x 4 bytes), then the hit; 16-byte aligned, room for instPrimID
RAYHIT = np.dtype({"names": ["org", "tnear", "dir", "time", "tfar", "mask", "id", "flags",
                             "Ng", "u", "v", "primID", "geomID", "instID"],
                   "formats": [("<f4", 3), "<f4", ("<f4", 3), "<f4", "<f4", "<u4", "<u4", "<u4",
                               ("<f4", 3), "<f4", "<f4", "<u4", "<u4", "<u4"],
                   "offsets": [0, 12, 16, 28, 32, 36, 40, 44, 48, 60, 64, 68, 72, 76], "itemsize": 96})
_INVALID_ID = 0xFFFFFFFF
_GEOMETRY_TYPE_TRIANGLE, _BUFFER_TYPE_INDEX, _BUFFER_TYPE_VERTEX = 0, 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
_SCENE_FLAG_ROBUST = 1 << 2


#: Embree's AVX-512 kernels need these CPU flags (its AVX512 target, Skylake-X and later)
AVX512_FLAGS = ("avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl")


def cpu_isas() -> list[str]:
    """The ``max_isa`` values whose kernels differ on this x86-64 CPU: SSE4.2, AVX2 where the CPU has AVX2 and FMA,
    AVX-512 where it has Embree's AVX-512 flags (a cap above the CPU's own set would repeat a lower one)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        text = ""
    flags = next((line for line in text.splitlines() if line.startswith("flags")), "").split()
    isas = ["sse4.2"]
    if "avx2" in flags and "fma" in flags:
        isas.append("avx2")
        if all(f in flags for f in AVX512_FLAGS):
            isas.append("avx512")
    return isas


def embree_library() -> ctypes.CDLL:
    """The Embree shared library that the installed embreex wheel carries (``embreex.libs/libembree4-*.so*``)."""
    import embreex

    here = Path(embreex.__file__).resolve().parent
    found = sorted((here.parent / "embreex.libs").glob("libembree4*.so*")) or sorted(here.glob("libembree4*.so*"))
    if not found:
        raise FileNotFoundError(f"no libembree4 shared library beside embreex in {here.parent}")
    lib = ctypes.CDLL(str(found[0]))
    vp, u, sz = ctypes.c_void_p, ctypes.c_uint, ctypes.c_size_t
    for name, res, args in (("rtcNewDevice", vp, [ctypes.c_char_p]), ("rtcGetDeviceError", ctypes.c_int, [vp]),
                            ("rtcNewScene", vp, [vp]), ("rtcNewGeometry", vp, [vp, ctypes.c_int]),
                            ("rtcSetSharedGeometryBuffer", None, [vp, ctypes.c_int, u, ctypes.c_int, vp, sz, sz, sz]),
                            ("rtcCommitGeometry", None, [vp]), ("rtcAttachGeometry", u, [vp, vp]),
                            ("rtcReleaseGeometry", None, [vp]), ("rtcCommitScene", None, [vp]),
                            ("rtcReleaseScene", None, [vp]), ("rtcSetSceneFlags", None, [vp, ctypes.c_int]),
                            ("rtcReleaseDevice", None, [vp]),
                            ("rtcIntersect1", None, [vp, vp, vp])):
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args
    return lib


class IsaScene:
    """Triangles [F, 3, 3] on an Embree device made with ``config`` (e.g. ``"max_isa=avx2"``), in a scene with
    Embree's robust (watertight) flag, as embreex builds its own: the same hits, bit for bit, on the same kernels."""

    def __init__(self, tris: np.ndarray, config: str):
        self._lib = lib = embree_library()
        self.config = config
        self._device = lib.rtcNewDevice(config.encode())
        if not self._device or lib.rtcGetDeviceError(self._device):
            raise ValueError(f"Embree rejected the device configuration {config!r}")
        # the buffers must outlive the scene: Embree reads them in place
        self._vertices = np.ascontiguousarray(np.asarray(tris, np.float32).reshape(-1, 3))
        self._indices = np.arange(len(self._vertices), dtype=np.uint32).reshape(-1, 3)
        self._scene = lib.rtcNewScene(self._device)
        lib.rtcSetSceneFlags(self._scene, _SCENE_FLAG_ROBUST)  # as embreex builds its scenes (its default)
        geom = lib.rtcNewGeometry(self._device, _GEOMETRY_TYPE_TRIANGLE)
        lib.rtcSetSharedGeometryBuffer(geom, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3, self._vertices.ctypes.data,
                                       0, 12, len(self._vertices))
        lib.rtcSetSharedGeometryBuffer(geom, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3, self._indices.ctypes.data,
                                       0, 12, len(self._indices))
        lib.rtcCommitGeometry(geom)
        lib.rtcAttachGeometry(self._scene, geom)
        lib.rtcReleaseGeometry(geom)
        lib.rtcCommitScene(self._scene)
        if lib.rtcGetDeviceError(self._device):
            raise RuntimeError(f"Embree failed to build the scene ({config!r})")

    def first_hits(self, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Embree's float32 distance as float64, inf for a miss; triangle index int64, -1 for a miss) per ray."""
        rh = np.zeros(len(origins), RAYHIT)
        rh["org"], rh["dir"] = origins, dirs
        rh["tfar"], rh["mask"], rh["geomID"], rh["primID"] = np.inf, 0xFFFFFFFF, _INVALID_ID, _INVALID_ID
        base, cast, scene = rh.ctypes.data, self._lib.rtcIntersect1, self._scene
        for i in range(len(rh)):
            cast(scene, base + i * RAYHIT.itemsize, None)
        hit = rh["geomID"] != _INVALID_ID
        return (np.where(hit, rh["tfar"].astype(np.float64), np.inf),
                np.where(hit, rh["primID"].astype(np.int64), -1))

    def __del__(self):
        lib = getattr(self, "_lib", None)
        if lib is not None and getattr(self, "_scene", None):
            lib.rtcReleaseScene(self._scene)
            lib.rtcReleaseDevice(self._device)
