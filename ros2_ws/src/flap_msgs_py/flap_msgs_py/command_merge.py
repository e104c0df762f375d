"""One actuator command per control tick: the per-node /flap/actuators/command messages merged by name.

On the ROS graph /flap/actuators/command carries one JointState per publishing node per tick (the
trajectory node sends flap_frequency, the attitude node the three servos), all stamped with the
tick. The simulator and the bridge merge them by joint name, and that stays so: they read the
per-node messages. A plot of `position[i]`, though, alternates between the nodes' messages (Hz, then
rad) and `position[3]` exists in none of them. So every bag also holds
/flap/actuators/command_merged (contract.ACTUATOR_COMMAND_MERGED): one JointState per tick, its
names the contract's ACTUATOR_JOINTS in that fixed order (then any other name seen, in the order
first seen), each position the tick's value or, where no node sent that joint for the tick, the
last value (NaN before the first), as the simulator holds it.

Why a separate topic written by the bag writers (the recorder, the embedded runner), not a merge at
the source or in place of /flap/actuators/command: the control nodes stay independent processes
that each answer their own joints (a merge at the source would need one node to own every
actuator), the recorded /flap/actuators/command stays exactly what went over the wire (the
recorder's promise: bytes unchanged, so a DDS bag and an embedded bag compare topic by topic), and
the merged topic is the same in both kinds of bag, so one Foxglove layout plots either.

    m = CommandMerger()
    for stamp_ns, values in per_node_commands:           # values: {joint name: position}
        for stamp, names, positions in m.add(stamp_ns, values):
            write(JointState stamped `stamp`)
    for ... in m.flush(): ...                            # at the end: the ticks still open

`add` closes a tick as soon as every joint of `joints` arrived for it, together with every older
open tick (messages of two nodes may arrive out of order); more than `max_open` open ticks close the
oldest (a node that never answers must not hold the topic back).
"""
from __future__ import annotations

import math

from .contract import ACTUATOR_JOINTS


class CommandMerger:
    """Per-node commands {name: value} stamped with their tick -> one merged (stamp, names, positions) per tick."""

    def __init__(self, joints=ACTUATOR_JOINTS, max_open: int = 50):
        self.joints = tuple(joints)
        self._required = frozenset(self.joints)
        self.max_open = max(1, int(max_open))
        self._last = {j: math.nan for j in self.joints}
        self._open: dict[int, dict] = {}

    @property
    def names(self) -> tuple:
        """The merged message's joint names, in order."""
        return tuple(self._last)

    def add(self, stamp_ns: int, values: dict) -> list:
        """Take one node's command for tick stamp_ns; returns the ticks this closes, oldest first."""
        stamp_ns = int(stamp_ns)
        tick = self._open.setdefault(stamp_ns, {})
        tick.update(values)
        if self._required <= tick.keys():
            return self._close(lambda s: s <= stamp_ns)
        if len(self._open) > self.max_open:
            oldest = min(self._open)
            return self._close(lambda s: s == oldest)
        return []

    def flush(self) -> list:
        """Close every open tick (end of the recording), oldest first."""
        return self._close(lambda s: True) if self._open else []

    def _close(self, which) -> list:
        out = []
        for stamp in sorted(s for s in self._open if which(s)):
            for name, value in self._open.pop(stamp).items():
                if math.isfinite(value):
                    self._last[name] = float(value)
                else:
                    self._last.setdefault(name, math.nan)
            out.append((stamp, self.names, tuple(self._last.values())))
        return out
