"""A real DAQ board through libcomedi (Linux Comedi drivers), via ctypes.

This is the only module that knows Comedi. :class:`ComediDaq` offers the same
analogue-in/analogue-out interface as the simulated DAQ: ``read_inputs()``
returns the six input channels in volts (pot1, tach1, pot2, tach2, vmon1,
vmon2 wired to channels ``ai_channels``), ``write_outputs(volts)`` drives the
two amplifier inputs (``ao_channels``), ``read_monitor()`` converts vmon1 and
vmon2 again (after a write: the voltage the amplifiers now apply). ``advance``
does nothing: the real arm moves on its own.
"""
from __future__ import annotations

import ctypes
import ctypes.util
from pathlib import Path
from typing import Sequence

AREF = {"ground": 0, "common": 1, "diff": 2}


class ComediError(RuntimeError):
    """libcomedi or the device is missing or refused a call."""


class _Range(ctypes.Structure):
    _fields_ = [("min", ctypes.c_double), ("max", ctypes.c_double), ("unit", ctypes.c_uint)]


def _library():
    name = ctypes.util.find_library("comedi")
    if name is None:
        raise ComediError("the comedi backend needs libcomedi (Debian package libcomedi0), "
                          "which is not installed")
    lib = ctypes.CDLL(name)
    lib.comedi_open.restype = ctypes.c_void_p
    lib.comedi_open.argtypes = [ctypes.c_char_p]
    lib.comedi_close.argtypes = [ctypes.c_void_p]
    lib.comedi_get_range.restype = ctypes.POINTER(_Range)
    lib.comedi_get_range.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint]
    lib.comedi_get_maxdata.restype = ctypes.c_uint
    lib.comedi_get_maxdata.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint]
    lib.comedi_data_read.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                     ctypes.c_uint, ctypes.POINTER(ctypes.c_uint)]
    lib.comedi_data_write.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                      ctypes.c_uint, ctypes.c_uint]
    lib.comedi_to_phys.restype = ctypes.c_double
    lib.comedi_to_phys.argtypes = [ctypes.c_uint, ctypes.POINTER(_Range), ctypes.c_uint]
    lib.comedi_from_phys.restype = ctypes.c_uint
    lib.comedi_from_phys.argtypes = [ctypes.c_double, ctypes.POINTER(_Range), ctypes.c_uint]
    return lib


class ComediDaq:
    """Analogue I/O on a Comedi device, e.g. ``/dev/comedi0``."""
    input_channels = ("pot1", "tach1", "pot2", "tach2", "vmon1", "vmon2")
    output_channels = ("ao1", "ao2")

    def __init__(self, device: str = "/dev/comedi0", ai_subdevice: int = 0, ao_subdevice: int = 1,
                 ai_channels: Sequence[int] = (0, 1, 2, 3, 4, 5), ao_channels: Sequence[int] = (0, 1),
                 ai_range: int = 0, ao_range: int = 0, aref: str = "ground"):
        if not Path(device).exists():
            raise ComediError(f"comedi device {device} does not exist (is the board's driver "
                              "loaded? set the hardware node's comedi_device parameter)")
        self._lib = _library()
        self._dev = self._lib.comedi_open(device.encode())
        if not self._dev:
            raise ComediError(f"comedi_open({device}) failed")
        self._aref = AREF[aref]
        self._ai = [(ai_subdevice, c, ai_range, self._range(ai_subdevice, c, ai_range),
                     self._lib.comedi_get_maxdata(self._dev, ai_subdevice, c)) for c in ai_channels]
        self._ao = [(ao_subdevice, c, ao_range, self._range(ao_subdevice, c, ao_range),
                     self._lib.comedi_get_maxdata(self._dev, ao_subdevice, c)) for c in ao_channels]
        self._raw = ctypes.c_uint(0)

    def _range(self, sub: int, chan: int, rng: int):
        r = self._lib.comedi_get_range(self._dev, sub, chan, rng)
        if not r:
            raise ComediError(f"comedi: no range {rng} on subdevice {sub} channel {chan}")
        return r

    def read_inputs(self) -> list[float]:
        return [self._read(*ai) for ai in self._ai]

    def read_monitor(self) -> list[float]:
        """vmon1 and vmon2 [V], converted now."""
        return [self._read(*self._ai[self.input_channels.index(c)]) for c in ("vmon1", "vmon2")]

    def _read(self, sub: int, chan: int, rng: int, r, maxdata: int) -> float:
        if self._lib.comedi_data_read(self._dev, sub, chan, rng, self._aref,
                                      ctypes.byref(self._raw)) < 0:
            raise ComediError(f"comedi_data_read failed on subdevice {sub} channel {chan}")
        return self._lib.comedi_to_phys(self._raw.value, r, maxdata)

    def write_outputs(self, volts: Sequence[float]) -> None:
        for (sub, chan, rng, r, maxdata), v in zip(self._ao, volts):
            raw = self._lib.comedi_from_phys(float(v), r, maxdata)
            if self._lib.comedi_data_write(self._dev, sub, chan, rng, self._aref, raw) < 0:
                raise ComediError(f"comedi_data_write failed on subdevice {sub} channel {chan}")

    def advance(self, dt: float) -> None:
        """Nothing to do: time passes on its own for a real arm."""

    def close(self) -> None:
        if self._dev:
            self._lib.comedi_close(self._dev)
            self._dev = None
