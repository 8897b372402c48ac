#!/usr/bin/python3
"""An independent CAN peer for the vcan tests, built on python-can (Debian's python3-can).

    python_can_peer.py receive CHANNEL COUNT   prints "ready", then one line per frame
    python_can_peer.py send CHANNEL FRAME...   sends the frames, prints "sent N"

A frame is written as "ID:FLAGS:DATA" in hex: FLAGS is a set of letters, x (extended),
f (FD), b (bit-rate switch), r (remote, DATA is then the DLC in decimal); e.g. "123:x:DEADBEEF".
Exit status 0 on success, 1 with a message on stderr otherwise.
"""
import sys

import can


def encode(msg):
    flags = ""
    if msg.is_extended_id:
        flags += "x"
    if msg.is_fd:
        flags += "f"
    if msg.bitrate_switch:
        flags += "b"
    if msg.is_remote_frame:
        return "%X:%sr:%d" % (msg.arbitration_id, flags, msg.dlc)
    return "%X:%s:%s" % (msg.arbitration_id, flags, bytes(msg.data).hex().upper())


def decode(text):
    ident, flags, data = text.split(":")
    if "r" in flags:
        return can.Message(arbitration_id=int(ident, 16), is_extended_id="x" in flags,
                           is_remote_frame=True, dlc=int(data))
    return can.Message(arbitration_id=int(ident, 16), is_extended_id="x" in flags,
                       is_fd="f" in flags, bitrate_switch="b" in flags,
                       data=bytes.fromhex(data))


def main(argv):
    mode, channel = argv[1], argv[2]
    with can.Bus(interface="socketcan", channel=channel, fd=True) as bus:
        if mode == "receive":
            count = int(argv[3])
            print("ready", flush=True)
            for _ in range(count):
                msg = bus.recv(timeout=30.0)
                if msg is None:
                    print("python-can peer: no frame within 30 s", file=sys.stderr)
                    return 1
                print(encode(msg), flush=True)
            return 0
        if mode == "send":
            for text in argv[3:]:
                bus.send(decode(text))
            print("sent %d" % (len(argv) - 3), flush=True)
            return 0
    print("python-can peer: unknown mode %r" % mode, file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
