#!/usr/bin/env python3
"""Watch a running affine-swarm from Python: one JSON line per sample on the wire.

    python3 watch.py ENDPOINT [--run ID] [--seconds S] [--hex]
    python3 watch.py --decode HEX

ENDPOINT is the router the swarm runs on (`endpoint` in the coordinator's
`out/<config>/run.json`, e.g. tcp/127.0.0.1:40123). The script opens a zenoh client
session there (multicast scouting off), subscribes to the samples of run ID (without
--run: of every run, each line naming its run) and decodes every payload as
docs/wire.md says, with the checks of the Rust decoder (version, trailing bytes,
lengths, finite numbers, agent id). It only subscribes: it publishes nothing and
declares no token. It ends after S seconds, or at Ctrl-C (or SIGTERM), and then
prints to standard error how many samples it printed and rejected.

Each line: run, agent, instant, initial, events, state (p̂ᵢ, or ẑᵢ in the
output-based scheme), comp (vᵢ for a leader, ŷᵢ for a follower), sent_unix_ns, and
source, the zenoh id of the session the sample's source info names (the agent's
own session, see "Who may send what" in docs/wire.md); --hex adds the payload.
`--decode HEX` decodes one payload given in hex and needs no zenoh at all.

Needs Python 3.8+ and the PyPI zenoh client (requirements.txt beside this file:
eclipse-zenoh, pinned to the version tested with the project's zenoh 1.10 routers).
"""

import argparse
import json
import math
import os
import queue
import re
import signal
import struct
import sys
import time

# docs/wire.md, "Envelope and version".
WIRE_VERSION = 8
# docs/wire.md, "The size limit": what the decoder may claim, in in-memory bytes.
LIMIT = 1 << 20

SAMPLE_KEY = re.compile(r"^affine/([^/]+)/agent/(\+?[0-9]+)/sample$")


class WireError(ValueError):
    """A payload that the Rust decoder would reject too."""


class Reader:
    """bincode 2's standard configuration, read back (docs/wire.md, "Encoding")."""

    def __init__(self, data):
        self.data = bytes(data)
        self.pos = 0
        # bincode's limit counts every value at its in-memory size, not its wire size.
        self.claimed = 0

    def claim(self, n):
        self.claimed += n
        if self.claimed > LIMIT:
            raise WireError("the message exceeds the 1 MiB limit")

    def take(self, n):
        if self.pos + n > len(self.data):
            raise WireError("truncated message")
        b = self.data[self.pos : self.pos + n]
        self.pos += n
        return b

    def u8(self):
        self.claim(1)
        return self.take(1)[0]

    def boolean(self):
        b = self.u8()
        if b > 1:
            raise WireError(f"invalid bool byte {b}")
        return b == 1

    def varint(self, bits):
        """An unsigned integer of `bits` bits: one byte below 251, else a marker
        (251: u16, 252: u32, 253: u64, 254: u128) and that many bytes, little-endian.
        A marker wider than the type is an error; a wide form of a small value is not
        (bincode accepts it)."""
        self.claim(bits // 8)
        first = self.take(1)[0]
        if first <= 250:
            return first
        widths = {251: 16, 252: 32, 253: 64, 254: 128}
        width = widths.get(first)
        if width is None or width > bits:
            raise WireError(f"invalid varint marker {first} for a u{bits}")
        return int.from_bytes(self.take(width // 8), "little")

    def f64(self):
        self.claim(8)
        return struct.unpack("<d", self.take(8))[0]

    def f64_vec(self):
        n = self.varint(64)
        if n * 8 > len(self.data) - self.pos:
            raise WireError(f"a sequence of {n} f64 overruns the message")
        return [self.f64() for _ in range(n)]


def decode_sample(payload):
    """A SampleMsg in its envelope (docs/wire.md, "SampleMsg"), as a dict."""
    if len(payload) == 0:
        raise WireError("empty payload")
    if payload[0] != WIRE_VERSION:
        raise WireError(f"wire version {payload[0]}, expected {WIRE_VERSION}")
    r = Reader(payload)
    r.u8()  # the version byte
    msg = {
        "agent": r.varint(32),
        "instant": r.varint(64),
        "initial": r.boolean(),
        "events": r.varint(64),
        "sent_unix_ns": r.varint(64),
        "state": r.f64_vec(),
        "comp": r.f64_vec(),
    }
    if r.pos != len(r.data):
        raise WireError(f"{len(r.data) - r.pos} trailing bytes after the message")
    for field in ("state", "comp"):
        if not all(math.isfinite(x) for x in msg[field]):
            raise WireError(f"{field} is not finite")
    if msg["agent"] == 0:
        raise WireError("agent id 0")
    return msg


def line(run, msg, source=None, payload=None):
    out = {
        "run": run,
        "agent": msg["agent"],
        "instant": msg["instant"],
        "initial": msg["initial"],
        "events": msg["events"],
        "state": msg["state"],
        "comp": msg["comp"],
        "sent_unix_ns": msg["sent_unix_ns"],
        "source": source,
    }
    if payload is not None:
        out["payload"] = payload.hex()
    # json writes floats as repr(): the shortest text that reads back to the same f64.
    return json.dumps(out, allow_nan=False)


def parse_key(key):
    """(run, agent id) of a sample key, or None."""
    m = SAMPLE_KEY.match(key)
    if m is None or int(m.group(2)) == 0:
        return None
    return m.group(1), int(m.group(2))


def watch(args):
    import zenoh  # only here: --decode needs no zenoh

    if args.run is not None and (
        not args.run or re.search(r"[/*$?#\s]", args.run) is not None
    ):
        sys.exit(f"watch.py: run id {args.run!r} is not a single key chunk")
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([args.endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("connect/timeout_ms", "10000")
    try:
        session = zenoh.open(config)
    except zenoh.ZError as e:
        sys.exit(f"watch.py: cannot connect to {args.endpoint}: {e}")
    run = args.run if args.run is not None else "*"
    key = f"affine/{run}/agent/*/sample"
    received = queue.Queue()
    # zenoh calls this on its own threads: hand the sample to the main thread.
    sub = session.declare_subscriber(key, received.put)
    print(f"watch.py: subscribed to {key} on {args.endpoint}", file=sys.stderr, flush=True)

    printed = rejected = 0
    deadline = None if args.seconds is None else time.monotonic() + args.seconds
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda _sig, _frame: stop.append(True))
    try:
        while not stop:
            wait = 0.2
            if deadline is not None:
                wait = deadline - time.monotonic()
                if wait <= 0:
                    break
                wait = min(wait, 0.2)
            try:
                sample = received.get(timeout=wait)
            except queue.Empty:
                continue
            k = str(sample.key_expr)
            parsed = parse_key(k)
            if parsed is None:
                continue
            payload = sample.payload.to_bytes()
            try:
                msg = decode_sample(payload)
                if msg["agent"] != parsed[1]:
                    raise WireError(f"agent {msg['agent']}'s sample on the key of agent {parsed[1]}")
            except WireError as e:
                rejected += 1
                print(f"watch.py: rejected a sample on {k}: {e}", file=sys.stderr, flush=True)
                continue
            info = sample.source_info
            source = str(info.source_id.zid) if info is not None else None
            try:
                print(line(parsed[0], msg, source, payload if args.hex else None), flush=True)
            except BrokenPipeError:  # e.g. piped into `head`: stop quietly
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
                break
            printed += 1
    finally:
        sub.undeclare()
        session.close()
    print(f"watch.py: {printed} samples printed, {rejected} rejected", file=sys.stderr, flush=True)


def main():
    p = argparse.ArgumentParser(
        description="Print every sample of a running affine-swarm as one JSON line."
    )
    p.add_argument("endpoint", nargs="?", help="the router, e.g. tcp/127.0.0.1:40123")
    p.add_argument("--run", help="the run id (default: every run on the router)")
    p.add_argument("--seconds", type=float, help="stop after this many seconds")
    p.add_argument("--hex", action="store_true", help="add each payload in hex")
    p.add_argument("--decode", metavar="HEX", help="decode one payload given in hex and exit")
    args = p.parse_args()
    if args.decode is not None:
        try:
            msg = decode_sample(bytes.fromhex(args.decode))
        except (ValueError, WireError) as e:
            sys.exit(f"watch.py: {e}")
        print(line(args.run, msg))
        return
    if args.endpoint is None:
        p.error("ENDPOINT is required (or --decode HEX)")
    if args.seconds is not None and not (args.seconds > 0 and math.isfinite(args.seconds)):
        p.error("--seconds must be a positive number")
    watch(args)


if __name__ == "__main__":
    main()
