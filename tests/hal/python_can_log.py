#!/usr/bin/python3
"""python-can's candump log reader and writer, as an independent check of ours.

    python_can_log.py read FILE    reads FILE with can.CanutilsLogReader, prints each message
    python_can_log.py read-any FILE...  reads each FILE with can.LogReader (the reader its
                                   suffix names: .log candump, .asc Vector ASC, .gz either
                                   compressed), each file's messages after a line "# FILE"
    python_can_log.py write FILE   writes a fixed set of messages with can.CanutilsLogWriter
                                   to FILE and prints them

One line a message: "TIMESTAMP_US ID FLAGS DATA", ID in hex, FLAGS letters of x (extended),
f (FD), b (BRS), s (ESI), r (remote; DATA is then its DLC), e (error frame: python-can keeps
no id or data for it), "-" for none.
"""
import sys

import can


def describe(msg):
    us = round(msg.timestamp * 1e6)
    if msg.is_error_frame:
        return "%d 0 e -" % us
    flags = ""
    flags += "x" if msg.is_extended_id else ""
    flags += "f" if msg.is_fd else ""
    flags += "b" if msg.bitrate_switch else ""
    flags += "s" if msg.error_state_indicator else ""
    if msg.is_remote_frame:
        return "%d %X %sr %d" % (us, msg.arbitration_id, flags, msg.dlc)
    return "%d %X %s %s" % (us, msg.arbitration_id, flags or "-", bytes(msg.data).hex().upper() or "-")


def messages():
    t = 1700000000.0
    data = bytes(range(1, 65))
    yield can.Message(timestamp=t + 0.000001, arbitration_id=0x123, data=data[:4], is_extended_id=False)
    yield can.Message(timestamp=t + 0.25, arbitration_id=0x0, data=b"", is_extended_id=False)
    yield can.Message(timestamp=t + 0.5, arbitration_id=0x1ABCDEF0, data=data[:8])
    yield can.Message(timestamp=t + 0.75, arbitration_id=0x321, is_remote_frame=True, dlc=0,
                      is_extended_id=False)
    yield can.Message(timestamp=t + 1.0, arbitration_id=0x456, data=data[:12], is_fd=True,
                      is_extended_id=False)
    yield can.Message(timestamp=t + 1.5, arbitration_id=0x1F000001, data=data, is_fd=True,
                      bitrate_switch=True, error_state_indicator=True)
    yield can.Message(timestamp=t + 2.0, is_error_frame=True, data=bytes(8))
    yield can.Message(timestamp=t + 2.5, arbitration_id=0x7FF, data=data[:1], is_rx=False,
                      is_extended_id=False)


def main(argv):
    mode, path = argv[1], argv[2]
    if mode == "read":
        for msg in can.CanutilsLogReader(path):
            print(describe(msg))
        return 0
    if mode == "read-any":
        for name in argv[2:]:
            print("# " + name)
            for msg in can.LogReader(name):
                print(describe(msg))
        return 0
    if mode == "write":
        writer = can.CanutilsLogWriter(path, channel="vcan0")
        for msg in messages():
            writer.on_message_received(msg)
            print(describe(msg))
        writer.stop()
        return 0
    print("unknown mode %r" % mode, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
