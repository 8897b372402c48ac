#!/usr/bin/python3
"""Reads a candump log with python-can's CanutilsLogReader and prints
`frames seconds` (the loop only, without interpreter start-up)."""
import sys
import time

import can

start = time.perf_counter()
frames = 0
for _ in can.CanutilsLogReader(sys.argv[1]):
    frames += 1
print(frames, time.perf_counter() - start)
