"""The firmware's fault policy, shared by the Python references of every numeric type.

Per sample, each input channel (a controller sensor or a shunt voltage) is *valid* when it is
finite and within its full-scale range (fixed point: when its bit of ``in.valid`` is set and
the code is within the range). An invalid channel is dropped for that sample and counted; a
channel invalid for ``fault_after`` consecutive samples (default 10, ``[control] fault_after``)
sets its fault bit. The status word (``out.fault``, at least 16 bits, 0 = nominal) carries:

* bit i (i < 12): channel i in fault,
* 0x1000 NONFINITE: a non-finite command or state (estimator reset),
* 0x2000 STATE_SAT: an internal fixed-point signal was saturated,
* 0x4000 CMD_SAT: a command / current at its limit (status only, not in FAULT_MASK).
"""
from __future__ import annotations

import numpy as np

MAX_CHANNELS = 12
FAULT_NONFINITE = 0x1000
FAULT_STATE_SAT = 0x2000
STATUS_CMD_SAT = 0x4000
FAULT_MASK = 0x3FFF
SHUNT_STATUS_OFF = 0x8000      # shunt: the R-L law scheduled off (status; design.shunt_schedule)
FAULT_HALT = 0x1FFF          # the bits that stop the law (channel faults, non-finite)
FAULT_AFTER_DEFAULT = 10
U32_MAX = 2 ** 32 - 1


class ChannelStatus:
    """``fault`` and ``word`` of a reference law that keeps its :class:`ChannelFaults` in
    ``self.channels`` (the firmware's ``s.latched != 0`` and ``out.fault``)."""

    @property
    def fault(self) -> bool:
        """A fault latched since reset."""
        return self.channels.fault

    @property
    def word(self) -> int:
        """The fault status word of the last step."""
        return self.channels.word


class ChannelFaults:
    """Run counters, the invalid mask and the counters of ``n`` channels (as the C code)."""

    def __init__(self, n: int, fault_after: int = FAULT_AFTER_DEFAULT):
        if not 1 <= n <= MAX_CHANNELS:
            raise ValueError(f"{n} channels: the fault word has room for 1..{MAX_CHANNELS}")
        self.n, self.fault_after = int(n), int(fault_after)
        self.reset()

    def reset(self) -> None:
        self.run = np.zeros(self.n, int)
        self.n_invalid = 0
        self.latched = 0
        self.word = 0
        self.invalid = 0

    def check(self, valid) -> int:
        """Update the counters from the per-channel validity; the channel-fault bits."""
        valid = np.asarray(valid, bool)
        bad = ~valid
        self.run = np.where(bad, np.minimum(self.run + 1, self.fault_after), 0)
        self.n_invalid = min(self.n_invalid + int(np.count_nonzero(bad)), U32_MAX)
        self.invalid = int(sum(1 << i for i in np.flatnonzero(bad)))
        return int(sum(1 << i for i in np.flatnonzero(self.run >= self.fault_after)))

    def finish(self, word: int) -> int:
        """Record this sample's status word (latching its fault bits); returns it."""
        self.word = int(word)
        self.latched |= self.word & FAULT_MASK
        return self.word

    @property
    def fault(self) -> bool:
        """A fault latched since reset."""
        return self.latched != 0


def fault_after(design: dict) -> int:
    """``active.fault_after`` of a design.json (``[control] fault_after`` of the case), else 10."""
    v = (design.get("active") or {}).get("fault_after", FAULT_AFTER_DEFAULT)
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 1000:
        raise ValueError(f"active.fault_after: {v!r}, expected an integer 1..1000")
    return v
