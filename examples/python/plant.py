#!/usr/bin/env python3
"""A reference external plant for affine-swarm: one agent's linear vehicle, outside Rust.

    python3 plant.py ENDPOINT RUN AGENT CONFIG INITIAL [--clock SPEEDUP] [--auth-file FILE]

ENDPOINT is the router (`{endpoint}` of `coordinator run --plant-cmd`), RUN the run
id, AGENT the 1-based agent id, CONFIG the scenario file (A, B, C and dt are read
from it with tomllib) and INITIAL the vehicle's state at t = 0 as comma-separated
numbers. It speaks docs/plant.md and nothing else, with the PyPI zenoh client
(requirements.txt beside this file) and the standard library:

- measurement (plant -> agent) on affine/RUN/plant/AGENT/measurement: the instant k
  as a little-endian u64, then y_k = p_k (state-based scheme) or y_k = C p_k
  (output-based, when the file has a C) as little-endian f64s;
- input (agent -> plant) on affine/RUN/plant/AGENT/input: k, then u_k, the same way.

The vehicle is p' = Ap + Bu, one forward-Euler step per instant, summed in the
order docs/plant.md gives (the order of the Rust reference, so that a lockstep run
on this plant gives the very events of `coordinator simulate`):

    p_{k+1}[i] = p_k[i] + dt * ((sum_j A[i][j] p_k[j]) + (sum_j B[i][j] u_k[j]))

Lockstep (the default): it announces y_0 until the first input arrives (every 50 ms:
the agent may subscribe after it starts), then steps once per input u_k of its
current instant k and publishes y_{k+1}. With --clock SPEEDUP it runs on its own
clock instead, one step per dt / SPEEDUP seconds of wall time from the first input
on, holding the newest input (zero-order hold), as a real vehicle would. It ends
when the coordinator's liveliness token goes, or at SIGINT/SIGTERM.

With --auth-file FILE it logs in to the router with the first `user:password` line
of FILE (zenoh's user/password authentication, as `coordinator run --auth-file`):
give plants a user of their own, which the router's access control lets speak on
the plant keys only (configs/acl-observers.json5, subject "plants").
"""

import argparse
import json
import math
import queue
import signal
import struct
import sys
import threading
import time
import tomllib


def read_model(path):
    """A, B, C (None in the state-based scheme) and dt of a scenario file."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    system = doc["system"]
    dt = float(doc.get("simulation", {}).get("dt", 0.01))
    return system["A"], system["B"], system.get("C"), dt


def matvec(m, x):
    """m x, each row summed over ascending columns from 0.0 (docs/plant.md)."""
    out = []
    for row in m:
        s = 0.0
        for a, v in zip(row, x):
            s += a * v
        out.append(0.0 + s)
    return out


def euler(a, b, dt, p, u):
    """One forward-Euler step of p' = Ap + Bu."""
    bu = matvec(b, u)
    dp = matvec(a, p)
    return [pi + dt * (dpi + bui) for pi, dpi, bui in zip(p, dp, bu)]


def encode(k, values):
    return struct.pack(f"<Q{len(values)}d", k, *values)


def decode(payload, m):
    """(k, u) of an input, or None if it is not k then m finite f64s."""
    if len(payload) != 8 + 8 * m:
        return None
    k, *u = struct.unpack(f"<Q{m}d", payload)
    if not all(math.isfinite(v) for v in u):
        return None
    return k, u


def take_option(argv, name, what):
    """Removes `name VALUE` from argv and returns VALUE (None if absent)."""
    if name not in argv:
        return None
    i = argv.index(name)
    if i + 1 >= len(argv):
        sys.exit(f"plant.py: {name} needs {what}")
    value = argv[i + 1]
    del argv[i:i + 2]
    return value


def read_login(path):
    """(user, password) from the first `user:password` line of the file at path."""
    try:
        with open(path, encoding="utf-8") as f:
            line = f.readline().strip()
    except OSError as e:
        sys.exit(f"plant.py: --auth-file {path}: {e.strerror}")
    user, sep, password = line.partition(":")
    if not sep or not user or not password:
        sys.exit(f"plant.py: --auth-file {path}: the first line is not user:password")
    return user, password


def parse_args(argv):
    """ENDPOINT RUN AGENT CONFIG INITIAL [--clock SPEEDUP] [--auth-file FILE], by
    hand: INITIAL may start with a minus sign, which argparse would take for an
    option."""
    argv = list(argv)
    clock = take_option(argv, "--clock", "SPEEDUP")
    if clock is not None:
        try:
            clock = float(clock)
        except ValueError:
            clock = 0.0
        if not clock > 0:
            sys.exit("plant.py: --clock SPEEDUP must be a number > 0")
    auth = take_option(argv, "--auth-file", "FILE")
    login = read_login(auth) if auth is not None else None
    if len(argv) != 5 or any(a in ("-h", "--help") for a in argv):
        sys.exit(__doc__)
    endpoint, run, agent, config, initial = argv
    return argparse.Namespace(endpoint=endpoint, run=run, agent=int(agent), config=config,
                              initial=initial, clock=clock, login=login)


def main():
    args = parse_args(sys.argv[1:])
    import zenoh

    a, b, c, dt = read_model(args.config)
    p = [float(v) for v in args.initial.split(",")]
    if len(p) != len(a):
        sys.exit(f"plant.py: INITIAL has {len(p)} numbers, A is {len(a)}x{len(a)}")
    m = len(b[0])
    measure = (lambda x: matvec(c, x)) if c is not None else (lambda x: list(x))

    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([args.endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("connect/timeout_ms", "10000")
    if args.login is not None:
        config.insert_json5("transport/auth/usrpwd/user", json.dumps(args.login[0]))
        config.insert_json5("transport/auth/usrpwd/password", json.dumps(args.login[1]))
    session = zenoh.open(config)
    base = f"affine/{args.run}/plant/{args.agent}"
    # Block, not drop, when the link is congested: a measurement lost in lockstep
    # would stall the agent until the plants timeout.
    pub = session.declare_publisher(f"{base}/measurement",
                                    congestion_control=zenoh.CongestionControl.BLOCK)
    sn = [0]

    def publish(k, state):
        sn[0] += 1
        pub.put(encode(k, measure(state)), source_info=zenoh.SourceInfo(pub.id, sn[0]))

    inputs = queue.Queue()
    stop = threading.Event()
    bound = []

    def on_input(sample):
        info = sample.source_info
        source = str(info.source_id.zid) if info is not None else None
        if not bound:
            bound.append(source)
        if source != bound[0]:
            return  # only the first session heard speaks for the agent
        got = decode(sample.payload.to_bytes(), m)
        if got is not None:
            inputs.put(got)

    def on_coordinator(sample):
        if sample.kind == zenoh.SampleKind.DELETE:
            stop.set()

    sub = session.declare_subscriber(f"{base}/input", on_input)
    alive = session.liveliness().declare_subscriber(
        f"affine/{args.run}/alive/coordinator", on_coordinator, history=True)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda _s, _f: stop.set())

    k = 0
    try:
        # Announce the state at t = 0 until the agent answers.
        while not stop.is_set():
            publish(0, p)
            try:
                first = inputs.get(timeout=0.05)
                break
            except queue.Empty:
                continue
        else:
            return
        if args.clock is None:
            got = first
            while not stop.is_set():
                if got is not None and got[0] == k:
                    p = euler(a, b, dt, p, got[1])
                    k += 1
                    publish(k, p)
                try:
                    got = inputs.get(timeout=0.2)
                except queue.Empty:
                    got = None
        else:
            period = dt / args.clock
            u = first[1]
            t0 = time.monotonic()
            while not stop.is_set():
                while True:
                    try:
                        u = inputs.get_nowait()[1]
                    except queue.Empty:
                        break
                p = euler(a, b, dt, p, u)
                k += 1
                publish(k, p)
                time.sleep(max(0.0, t0 + k * period - time.monotonic()))
    finally:
        sub.undeclare()
        alive.undeclare()
        session.close()
        print(f"plant.py: agent {args.agent}: {k} steps", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
