"""A real DAQ board through libcomedi (Linux Comedi drivers), via ctypes.

This is the only module that knows Comedi. :class:`ComediDaq` offers the same
analogue-in/analogue-out interface as the simulated DAQ, one channel set per
joint of an arm of ``joints`` joints: ``read_inputs()`` returns the input
channels in volts (pot1, tach1, ..., potn, tachn, vmon1, ..., vmonn, wired to
the board's channels ``ai_channels``, consecutive from 0 unless given),
``write_outputs(volts)`` drives the amplifier inputs ao1..aon
(``ao_channels``), ``read_monitor()`` converts vmon1..vmonn again (after a
write: the voltage the amplifiers now apply). ``advance`` does nothing: the
real arm moves on its own.

Ranges are chosen per channel by voltage, as the thesis's boards were set
(table 3.1): ``ai_ranges`` gives each input's ±V (the DD2lm: link 1's
channels ±10 V, link 2's ±2.5 V, whose tachometer gives a quarter of the
volts; from :func:`dd2lm_hw.calibration.input_ranges`), ``ao_range`` the
outputs' ±V; ``comedi_find_range`` picks the board's smallest range that
holds it, and :attr:`ComediDaq.input_ranges` reports what was picked (the
hardware node refuses a board whose ranges are not the calibration's). The
analogue reference (``aref``: ground, common, diff) applies to every read and
write. A failed read or write raises :class:`ComediError` naming the channel.
"""
from __future__ import annotations

import ctypes
import ctypes.util
from pathlib import Path
from typing import Sequence

AREF = {"ground": 0, "common": 1, "diff": 2}
UNIT_VOLT = 0  # comedi's UNIT_volt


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
    lib.comedi_find_range.restype = ctypes.c_int
    lib.comedi_find_range.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                      ctypes.c_double, ctypes.c_double]
    return lib


class ComediDaq:
    """Analogue I/O on a Comedi device, e.g. ``/dev/comedi0``, for an arm of ``joints`` joints."""

    def __init__(self, device: str = "/dev/comedi0", ai_subdevice: int = 0, ao_subdevice: int = 1,
                 ai_channels: Sequence[int] | None = None, ao_channels: Sequence[int] | None = None,
                 ai_ranges: Sequence[float] | None = None, ao_range: float = 10.0,
                 aref: str = "ground", joints: int = 2):
        from dd2lm_sim.daq import input_channels, output_channels

        if not (isinstance(joints, int) and joints >= 1):
            raise ComediError(f"joints = {joints!r}: must be an integer >= 1")
        self.input_channels, self.output_channels = input_channels(joints), output_channels(joints)
        n_in, n_out = len(self.input_channels), joints
        ai_channels = tuple(range(n_in)) if ai_channels is None else tuple(ai_channels)
        ao_channels = tuple(range(n_out)) if ao_channels is None else tuple(ao_channels)
        ai_ranges = (10.0,) * n_in if ai_ranges is None else tuple(ai_ranges)
        for name, given, want, what in (("ai_channels", ai_channels, n_in, "board channels"),
                                        ("ai_ranges", ai_ranges, n_in, "ranges"),
                                        ("ao_channels", ao_channels, n_out, "board channels")):
            if len(given) != want:
                wired = self.input_channels if name.startswith("ai") else self.output_channels
                raise ComediError(f"{name}: {len(given)} {what} for the {want} channels "
                                  f"{', '.join(wired)} of {joints} joints")
        if aref not in AREF:
            raise ComediError(f"aref = {aref!r}: must be one of {', '.join(AREF)}")
        if not Path(device).exists():
            raise ComediError(f"comedi device {device} does not exist (is the board's driver "
                              "loaded? set the hardware node's comedi_device parameter)")
        self._lib = _library()
        self._dev = self._lib.comedi_open(device.encode())
        if not self._dev:
            raise ComediError(f"comedi_open({device}) failed")
        self._aref = AREF[aref]
        try:
            self._ai = [self._channel(ai_subdevice, c, v) for c, v in zip(ai_channels, ai_ranges)]
            self._ao = [self._channel(ao_subdevice, c, ao_range) for c in ao_channels]
        except ComediError:
            self.close()
            raise
        self._monitors = self._ai[2 * joints:]   # vmon1..vmonn, after every pot and tach
        self._raw = ctypes.c_uint(0)

    def _channel(self, sub: int, chan: int, volts: float):
        """(subdevice, channel, range index, range, maxdata) of the smallest range holding ±volts."""
        rng = self._lib.comedi_find_range(self._dev, sub, chan, UNIT_VOLT, -float(volts), float(volts))
        if rng < 0:
            raise ComediError(f"comedi: no range of subdevice {sub} channel {chan} holds ±{volts:g} V")
        r = self._lib.comedi_get_range(self._dev, sub, chan, rng)
        if not r:
            raise ComediError(f"comedi: no range {rng} on subdevice {sub} channel {chan}")
        return sub, chan, rng, r, self._lib.comedi_get_maxdata(self._dev, sub, chan)

    @property
    def input_ranges(self) -> tuple[float, ...]:
        """The ±V of the range each input channel reads with (the board's choice)."""
        return tuple(float(r.contents.max) for _, _, _, r, _ in self._ai)

    def read_inputs(self) -> list[float]:
        return [self._read(*ai) for ai in self._ai]

    def read_monitor(self) -> list[float]:
        """vmon1..vmonn [V], converted now."""
        return [self._read(*ai) for ai in self._monitors]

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
