#!/usr/bin/env python3
"""examples/python/plant.py with one agent's plant misbehaving, for tests/plant.rs.

    python3 faulty.py SPOILED ENDPOINT RUN AGENT CONFIG INITIAL [plant.py options]

For every AGENT but SPOILED this is plant.py itself. For SPOILED, around each
measurement y_k it publishes from k = 1 on (once the agent has answered, so the
agent has bound this plant's session), before the good one:

- through the plant's own session, a measurement of the wrong length (y_k less its
  last component), one holding a NaN, and from k = 2 on one of instant 0 (an instant
  that goes backwards), every value of the last two shifted far away;
- through a second session (a second plant for the same agent), y_k + 100 at the
  same instant.

The agent must refuse all of them (counted as plant_malformed, plant_backwards and
plant_foreign) and apply none: the run's events and states stay those of
`coordinator simulate`. With N steps the counts are exactly 2N, N - 1 and N.
"""

import math
import os
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python"))

import plant  # noqa: E402  (examples/python/plant.py)
import zenoh  # noqa: E402


def pack(k, values):
    return struct.pack(f"<Q{len(values)}d", k, *values)


class SpoiledPublisher:
    """The plant's measurement publisher, with the refused ones sent first."""

    def __init__(self, pub, rogue):
        self.pub, self.rogue, self.sn = pub, rogue, 0

    @property
    def id(self):
        return self.pub.id

    def put(self, payload, source_info=None):
        k, *y = struct.unpack(f"<Q{(len(payload) - 8) // 8}d", payload)
        if k >= 1:
            own = dict(source_info=source_info)
            self.pub.put(pack(k, y[:-1]), **own)
            self.pub.put(pack(k, [math.nan] + [v + 1e3 for v in y[1:]]), **own)
            if k >= 2:
                self.pub.put(pack(0, [v + 1e3 for v in y]), **own)
            self.sn += 1
            self.rogue.put(pack(k, [v + 100.0 for v in y]),
                           source_info=zenoh.SourceInfo(self.rogue.id, self.sn))
        self.pub.put(payload, source_info=source_info)

    def undeclare(self):
        self.rogue.undeclare()
        self.pub.undeclare()


class SpoiledSession:
    """The plant's session, plus a second one that speaks on the same key."""

    def __init__(self, session, rogue):
        self.session, self.rogue = session, rogue

    def declare_publisher(self, key, **options):
        return SpoiledPublisher(self.session.declare_publisher(key, **options),
                                self.rogue.declare_publisher(key, **options))

    def close(self):
        self.rogue.close()
        self.session.close()

    def __getattr__(self, name):
        return getattr(self.session, name)


def main():
    spoiled, argv = int(sys.argv[1]), sys.argv[2:]
    if int(argv[2]) == spoiled:
        real_open = zenoh.open
        zenoh.open = lambda config: SpoiledSession(real_open(config), real_open(config))
    sys.argv = [sys.argv[0]] + argv
    plant.main()


if __name__ == "__main__":
    main()
