#!/usr/bin/python3
"""A tester playing the driver-controls node on a HIL bus, with python-can and canmatrix only.

    driver_tester.py CHANNEL DBC [--paddle up|down] [--at-kmh V] [--timeout S] [--period-ms P]

It sends DRV_DriverControls every P ms (selector Manual, the paddle as below), encoded with
canmatrix from the DBC and E2E-protected here (CRC-8 SAE J1850 over the DBC's E2EDataID and
the payload, 4-bit alive counter), so it needs nothing of the project's code. It reads
TCU_Status, checks its CRC and decodes it with canmatrix. Once the TCU reports Normal, gear 1
and at least V km/h, it holds the paddle for 100 ms, then waits until TCU_Status reports the
next gear in Drive phase. flyshift-plant runs with --external-driver, so this script is the
only driver-controls node on the bus.

Prints "ready" when the bus is open, "status ..." lines while waiting, "paddle ..." when it
presses, and "shifted ..." when the TCU has shifted; exit 0 then, 1 on timeout or error.
"""
import argparse
import sys
import threading
import time

import can
import canmatrix.formats


def crc8_sae_j1850(data, crc=0xFF):
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def e2e_crc(data_id, payload):
    """E2E profile 1 style, DataIDMode BOTH: data ID low byte, high byte, payload bytes 1..n-1."""
    return crc8_sae_j1850(bytes([data_id & 0xFF, data_id >> 8]) + bytes(payload[1:]))


class Driver:
    def __init__(self, bus, frame, period_s):
        self.bus = bus
        self.frame = frame
        self.data_id = int(frame.attributes["E2EDataID"])
        self.period_s = period_s
        self.paddle_up = False
        self.paddle_down = False
        self.counter = 0
        self.sent = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def message(self):
        payload = bytearray(self.frame.encode({
            "CRC8": 0, "AliveCounter": self.counter, "SelectorPosition": 4,  # Manual
            "KickdownSwitch": 0, "PaddleUp": int(self.paddle_up),
            "PaddleDown": int(self.paddle_down), "BrakePedalSwitch": 0, "BrakePressure_bar": 0}))
        payload[0] = e2e_crc(self.data_id, payload)
        self.counter = (self.counter + 1) & 0x0F
        return can.Message(arbitration_id=self.frame.arbitration_id.id, is_extended_id=False,
                           data=bytes(payload))

    def run(self):
        deadline = time.monotonic()
        while not self.stop.is_set():
            self.bus.send(self.message())
            self.sent += 1
            deadline += self.period_s
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                deadline = time.monotonic()


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("channel")
    parser.add_argument("dbc")
    parser.add_argument("--paddle", choices=["up", "down"], default="up")
    parser.add_argument("--at-kmh", type=float, default=20.0)
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--period-ms", type=float, default=5.0)
    args = parser.parse_args(argv[1:])

    db = canmatrix.formats.loadp_flat(args.dbc)
    drv = db.frame_by_name("DRV_DriverControls")
    status = db.frame_by_name("TCU_Status")
    status_id = status.arbitration_id.id
    status_data_id = int(status.attributes["E2EDataID"])

    with can.Bus(interface="socketcan", channel=args.channel) as bus:
        bus.set_filters([{"can_id": status_id, "can_mask": 0x7FF, "extended": False}])
        driver = Driver(bus, drv, args.period_ms / 1000.0)
        driver.thread.start()
        print("ready", flush=True)
        end = time.monotonic() + args.timeout
        decoded = bad_crc = 0
        pressed_in_gear = None
        released_at = None
        last_print = 0.0
        try:
            while time.monotonic() < end:
                msg = bus.recv(timeout=1.0)
                if msg is None or msg.arbitration_id != status_id:
                    continue
                if len(msg.data) != status.size or msg.data[0] != e2e_crc(status_data_id, msg.data):
                    bad_crc += 1
                    continue
                signals = status.decode(bytes(msg.data))
                decoded += 1
                mode = str(signals["TcuOperatingMode"].named_value)
                gear = int(signals["GearCurrent"].raw_value)
                target = int(signals["GearTarget"].raw_value)
                phase = str(signals["ShiftPhase"].named_value)
                speed = float(signals["VehicleSpeed_kph"].phys_value)
                now = time.monotonic()
                if now - last_print > 1.0:
                    print("status mode=%s gear=%d target=%d phase=%s speed=%.1f"
                          % (mode, gear, target, phase, speed), flush=True)
                    last_print = now
                if released_at is None and pressed_in_gear is None and mode == "Normal" \
                        and speed >= args.at_kmh and phase == "Drive":
                    pressed_in_gear = gear
                    if args.paddle == "up":
                        driver.paddle_up = True
                    else:
                        driver.paddle_down = True
                    print("paddle %s in gear %d at %.1f km/h" % (args.paddle, gear, speed),
                          flush=True)
                    pressed_at = now
                if pressed_in_gear is not None and released_at is None and now - pressed_at > 0.1:
                    driver.paddle_up = driver.paddle_down = False
                    released_at = now
                wanted = None
                if pressed_in_gear is not None:
                    wanted = pressed_in_gear + (1 if args.paddle == "up" else -1)
                if released_at is not None and gear == wanted and phase == "Drive":
                    print("shifted %d -> %d (mode %s, %.1f km/h); %d TCU_Status decoded, %d with "
                          "a bad CRC, %d DRV_DriverControls sent"
                          % (pressed_in_gear, gear, mode, speed, decoded, bad_crc, driver.sent),
                          flush=True)
                    return 0
            print("driver tester: no shift within %.0f s (%d TCU_Status decoded, %d with a bad "
                  "CRC, paddle %s)" % (args.timeout, decoded, bad_crc,
                                       "pressed" if pressed_in_gear is not None else "never pressed"),
                  file=sys.stderr)
            return 1
        finally:
            driver.stop.set()
            driver.thread.join()


if __name__ == "__main__":
    sys.exit(main(sys.argv))
