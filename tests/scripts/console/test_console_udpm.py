"""The console's ops-bus receive path (scripts/console/svoc_console/udpm.py) on real udpm in a private
network namespace (scripts/netns.sh): the kernel filter lets whole LCM messages through and drops
fragments and junk before the console is woken; a real LCM publisher's messages arrive intact."""

import os
import socket
import struct
import sys
import time
import unittest

from svoc_console import udpm

URL = "udpm://239.255.76.67:7673?ttl=0"
DST = ("239.255.76.67", 7673)


def sender():
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    return tx


def drain(rx, seconds=0.5):
    got, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        got += rx.poll(0.05)
    return got


class ConsoleUdpmTest(unittest.TestCase):
    def test_TheKernelFilterDropsFragmentsAndJunkAndKeepsWholeMessages(self):
        rx = udpm.Receiver(URL)
        tx = sender()
        tx.sendto(struct.pack(">II", 0x4C433032, 1) + b"SVOC_TELEM\0" + b"abc", DST)
        for i in range(100):  # a fragmented message (LC03), as the full-rate telemetry is sent
            tx.sendto(struct.pack(">IIIHH", 0x4C433033, 2, 140000, i, 100) + b"f" * 1400, DST)
        tx.sendto(b"junk", DST)
        tx.sendto(struct.pack(">II", 0x4C433032, 3) + b"SVOC_STATUS_RT\0" + b"xy", DST)
        got = drain(rx)
        self.assertEqual(got, [("SVOC_TELEM", b"abc"), ("SVOC_STATUS_RT", b"xy")])
        self.assertEqual(rx.malformed, 0, "fragments and junk must not reach user space")
        rx.close()
        tx.close()

    def test_MessagesFromLcmsOwnPublisherArriveIntact(self):
        import lcm  # PyPI lcm (build/venv)
        sys.path.insert(0, os.path.join(os.environ["SVOC_BUILD"], "lcm_types", "python"))
        from svoc_lcm import reset_ack_t  # lcm-gen --python at build time
        rx = udpm.Receiver(URL)
        lc = lcm.LCM(URL)
        m = reset_ack_t()
        m.seq = 42
        m.accepted = True
        lc.publish("SVOC_RESET_ACK", m.encode())
        got = drain(rx)
        self.assertEqual(len(got), 1)
        self.assertEqual(got[0][0], "SVOC_RESET_ACK")
        back = reset_ack_t.decode(got[0][1])
        self.assertEqual((back.seq, back.accepted), (42, True))
        rx.close()


if __name__ == "__main__":
    sys.exit(unittest.main())
