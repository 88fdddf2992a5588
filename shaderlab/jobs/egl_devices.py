"""Which EGL device a farm worker opens its context on: the one that is the GPU Ray assigned it."""

from __future__ import annotations

EGL_CUDA_DEVICE_NV = 0x323A


def egl_devices(lib: str = "libEGL.so.1") -> list[int | None]:
    """The EGL devices (eglQueryDevicesEXT's list, whose index moderngl's `device_index` takes), each
    with its CUDA ordinal from EGL_NV_device_cuda's EGL_CUDA_DEVICE_NV attribute, or None (Mesa)."""
    import ctypes

    try:
        egl = ctypes.CDLL(lib)
    except OSError:
        return []
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query_devices = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    query_attrib = egl.eglGetProcAddress(b"eglQueryDeviceAttribEXT")
    if not query_devices or not query_attrib:
        return []
    devices_fn = ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_int)
    )(query_devices)
    attrib_fn = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_ssize_t))(
        query_attrib
    )
    count = ctypes.c_int(0)
    if not devices_fn(0, None, ctypes.byref(count)) or count.value <= 0:
        return []
    devices = (ctypes.c_void_p * count.value)()
    if not devices_fn(count.value, devices, ctypes.byref(count)):
        return []
    out: list[int | None] = []
    for index in range(count.value):
        value = ctypes.c_ssize_t(-1)
        ok = attrib_fn(devices[index], EGL_CUDA_DEVICE_NV, ctypes.byref(value))
        out.append(int(value.value) if ok else None)
    return out


def pick_egl_device(devices: list[int | None], cuda_ids: list[int]) -> int | None:
    """The index of the EGL device that is CUDA device `cuda_ids[0]` (the GPU Ray assigned), or None."""
    if not cuda_ids:
        return None
    for index, cuda in enumerate(devices):
        if cuda is not None and cuda == int(cuda_ids[0]):
            return index
    return None


def egl_device_for_cuda(cuda_ids: list[int], lib: str = "libEGL.so.1") -> int | None:
    """The EGL device index for the GPU Ray gave this worker (`ray.get_gpu_ids()`, physical ordinals).

    NVIDIA's EGL lists every GPU of the node whatever CUDA_VISIBLE_DEVICES says, and its
    EGL_CUDA_DEVICE_NV attribute is the physical ordinal. None where no device reports that id
    (Mesa, no NVIDIA driver): the context then opens on EGL's default device.
    """
    return pick_egl_device(egl_devices(lib), cuda_ids) if cuda_ids else None
