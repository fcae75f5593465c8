"""The console's own receive path of the ops bus (LCM udpm): only whole single-datagram messages.

Why not the PyPI ``lcm`` module's: every subscriber of a udpm bus is sent every datagram of that bus,
and on the ops bus most of them are the fragments ("LC03") of the full-rate telemetry
(``SVOC_TELEM_FULL``, 20-sample batches of ~11 kB, 1000 per second, for lcm-logger). LCM would wake
the console for each fragment, reassemble the batch and drop it (no subscriber): a few thousand
wake-ups a second on the cores the lock-step loop uses. Here a classic BPF socket filter drops
every datagram that is not a whole message ("LC02") in the kernel, before it wakes anyone; the
console needs none of the larger messages (status_t, the largest it reads, is < 1 KB). Also no
reassembly buffer a forged fragment header could make huge.

URL forms accepted: those of ``io_drivers/lcm/lcm_url.hpp`` (udpm://A.B.C.D:PORT with ttl and
recv_buf_size, each at most once); anything else is a ValueError naming what is wrong.
"""

import ctypes
import ipaddress
import select
import socket
import struct
import urllib.parse

MAGIC_SHORT = 0x4C433032  # "LC02": one whole message
MAX_CHANNEL = 63
SO_ATTACH_FILTER = 26     # <asm-generic/socket.h>
IP_MULTICAST_ALL = 49     # <linux/in.h>

# Classic BPF over the UDP datagram as a UDP socket's filter sees it: the 8-byte UDP header first,
# then the payload. Keep the datagram (return its whole length) iff payload[0:4] == "LC02".
#   ld [8]; jeq #LC02, keep, drop; keep: ret #0xffffffff; drop: ret #0
_BPF = [(0x20, 0, 0, 8), (0x15, 0, 1, MAGIC_SHORT), (0x06, 0, 0, 0xFFFFFFFF), (0x06, 0, 0, 0)]


class _SockFilter(ctypes.Structure):
    _fields_ = [("code", ctypes.c_uint16), ("jt", ctypes.c_uint8), ("jf", ctypes.c_uint8), ("k", ctypes.c_uint32)]


class _SockFprog(ctypes.Structure):
    _fields_ = [("len", ctypes.c_uint16), ("filter", ctypes.POINTER(_SockFilter))]


def parse_url(url):
    """-> (group, port, recv_buf_size or 0)."""
    u = urllib.parse.urlsplit(url)
    if u.scheme != "udpm" or u.path or u.fragment:
        raise ValueError(f"{url!r}: the ops bus must be udpm://A.B.C.D:PORT[?ttl=N&recv_buf_size=BYTES]")
    host, sep, port = u.netloc.rpartition(":")
    if not sep:
        raise ValueError(f"{url!r}: the port is missing (udpm://A.B.C.D:PORT)")
    try:
        group = ipaddress.IPv4Address(host)
        port_n = int(port) if sep and port.isdigit() else -1
    except ValueError:
        raise ValueError(f"{url!r}: the group must be a dotted IPv4 multicast address") from None
    if not group.is_multicast:
        raise ValueError(f"{url!r}: {group} is not a multicast group (224.0.0.0/4)")
    if not 1 <= port_n <= 65535:
        raise ValueError(f"{url!r}: the port must be 1..65535")
    opts = urllib.parse.parse_qs(u.query, keep_blank_values=True, strict_parsing=False) if u.query else {}
    rcvbuf = 0
    for k, v in opts.items():
        if len(v) != 1 or k not in ("ttl", "recv_buf_size") or not v[0].isdigit():
            raise ValueError(f"{url!r}: option {k!r} (allowed once each: ttl=0..255, recv_buf_size=4096..268435456)")
        if k == "ttl" and int(v[0]) > 255:
            raise ValueError(f"{url!r}: ttl must be 0..255")
        if k == "recv_buf_size":
            rcvbuf = int(v[0])
            if not 4096 <= rcvbuf <= 268435456:
                raise ValueError(f"{url!r}: recv_buf_size must be 4096..268435456")
    return str(group), port_n, rcvbuf


def parse_datagram(pkt):
    """-> (channel, payload) of a whole LCM message, or None (fragment, malformed)."""
    if len(pkt) < 9 or struct.unpack_from(">I", pkt)[0] != MAGIC_SHORT:
        return None
    end = pkt.find(b"\0", 8, 8 + MAX_CHANNEL + 1)
    if end <= 8:
        return None
    try:
        channel = pkt[8:end].decode("ascii")
    except UnicodeDecodeError:
        return None
    return channel, pkt[end + 1:]


class Receiver:
    """One socket joined to the bus, with the kernel filter. poll(timeout_s) -> [(channel, payload)]."""

    def __init__(self, url):
        group, port, rcvbuf = parse_url(url)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if rcvbuf:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
            ins = (_SockFilter * len(_BPF))(*[_SockFilter(*i) for i in _BPF])
            prog = _SockFprog(len(_BPF), ins)
            s.setsockopt(socket.SOL_SOCKET, SO_ATTACH_FILTER, bytes(memoryview(prog)))
            s.bind((group, port))
            s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                         socket.inet_aton(group) + socket.inet_aton("0.0.0.0"))
            s.setsockopt(socket.IPPROTO_IP, IP_MULTICAST_ALL, 0)
            s.setblocking(False)
        except OSError:
            s.close()
            raise
        self.sock = s
        self.malformed = 0

    def poll(self, timeout_s, max_messages=256):
        r, _, _ = select.select([self.sock], [], [], timeout_s)
        out = []
        if not r:
            return out
        while len(out) < max_messages:
            try:
                pkt = self.sock.recv(65536)
            except BlockingIOError:
                break
            m = parse_datagram(pkt)
            if m is None:
                self.malformed += 1
            else:
                out.append(m)
        return out

    def close(self):
        self.sock.close()
