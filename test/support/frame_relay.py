"""A userspace link stage: every Ethernet frame from one interface goes out on the other
``delay`` seconds later (this kernel has no sch_netem to delay them).

    python frame_relay.py DEV_A DEV_B

Run inside the middle namespace of :class:`impaired_link.ImpairedLink`, with
one veth end towards each host. Two AF_PACKET sockets read every frame (not
the ones the relay itself sent); each frame is held in a FIFO until it is
due, so a constant delay keeps the order. Standard input takes commands, one
per line: ``delay SECONDS`` (0 forwards at once). It runs at SCHED_FIFO 1
when it may: above every normal process (on a loaded machine a relay at
normal priority fell behind, holding frames for up to a second), below
the stack's real-time nodes (40-60; at 70, above them, it starved the
recorder, which lost half the ticks). It exits when its standard input
closes.
"""
from __future__ import annotations

import collections
import os
import select
import socket
import sys
import time

ETH_P_ALL = 0x0003


def _socket(dev: str) -> socket.socket:
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    s.bind((dev, 0))
    s.setblocking(False)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    return s


def main(argv: list[str]) -> int:
    a, b = _socket(argv[0]), _socket(argv[1])
    other = {a: b, b: a}
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (PermissionError, OSError):
        pass
    delay = 0.0
    queue: collections.deque = collections.deque()  # (due [s monotonic], socket out, frame)
    stdin = sys.stdin.fileno()
    buffer = b""
    while True:
        timeout = max(0.0, queue[0][0] - time.monotonic()) if queue else 0.5
        ready, _, _ = select.select([a, b, stdin], [], [], timeout)
        now = time.monotonic()
        for s in ready:
            if s == stdin:
                chunk = os.read(stdin, 4096)
                if not chunk:
                    return 0
                buffer += chunk
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    words = line.decode().split()
                    if words[:1] == ["delay"]:
                        delay = float(words[1])
                continue
            while True:
                try:
                    frame, address = s.recvfrom(65535)
                except BlockingIOError:
                    break
                if address[2] == socket.PACKET_OUTGOING:
                    continue
                queue.append((now + delay, other[s], frame))
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, out, frame = queue.popleft()
            try:
                out.send(frame)
            except OSError:
                pass  # (a frame the other side cannot take is lost, as on a wire)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
