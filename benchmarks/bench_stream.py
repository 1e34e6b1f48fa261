"""Streaming 6 servos on the emulator: cycles/s and loop jitter, beside the stock SDK loop and
the physical limit of a 1 Mbps and a 4 Mbps bus for the same packets.

Run: python benchmarks/bench_stream.py [--repeat 3]

The emulator runs in its own process (as servos are separate hardware), serving a pty. Each
figure is the median over ``--repeat`` runs:

* driver, as fast as possible: ``drivers.base.stream`` of a 10 kHz trajectory (every
  deadline is already past, so each cycle starts when the previous one ends) with the
  ``DynamixelDriver`` (per cycle one GroupSyncWrite of Goal Position, one sync read of
  Present Position, Hardware Error Status every 10th cycle);
* driver at 500 Hz real time: achieved rate and p50/p99 of |start - deadline|; a cycle
  starts late when the one before took longer than 2 ms, so compare the p99 jitter with
  the p99 cycle time of the fast run (on a busy machine the emulator process waits for a CPU);
* stock SDK loop: ``PortHandler`` + ``Protocol2PacketHandler`` + ``GroupSyncWrite.txPacket``
  + ``GroupSyncRead.txRxPacket``, the same packets without the driver's checks and fixes;
* bus limit: the bytes per cycle counted by the emulator (both directions, averaged over
  the fast run, so the 1-in-10 hardware-error read is included) × 10 bits (8N1) / baud,
  plus one return delay per reply (the config's ``return_delay_us``). USB adapters add
  their latency timer per turnaround on top (1 ms on an FTDI set to low latency).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from dynamixel_sdk import GroupSyncRead, GroupSyncWrite, PortHandler, Protocol2PacketHandler
from dynamixel_sdk.robotis_def import COMM_SUCCESS

from drivers import protocol2 as p2
from drivers.base import stream
from drivers.dynamixel import DynamixelDriver
from drivers.protocol2 import ADDR_GOAL_POSITION, ADDR_PRESENT_POSITION, u32
from planner.config import CellConfig, builtin_config_dir, load_config
from planner.motion.trajectory import JointTrajectory

EMULATOR = """
import sys
from drivers.emulator import ServoEmulator
with ServoEmulator({ids!r}, baudrate={baud}) as emu:
    print(emu.port, flush=True)
    for _ in sys.stdin:
        with emu.lock:
            print(emu.bytes_in, emu.bytes_out, flush=True)
"""


class EmulatorProcess:
    """The servo emulator in a child process; :meth:`bytes` asks it for its byte counters."""

    def __init__(self, ids: list[int], baud: int):
        self.proc = subprocess.Popen(
            [sys.executable, "-c", EMULATOR.format(ids=ids, baud=baud)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.port = self.proc.stdout.readline().strip()

    def bytes(self) -> int:
        self.proc.stdin.write("\n")
        self.proc.stdin.flush()
        received, sent = map(int, self.proc.stdout.readline().split())
        return received + sent

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=10)


def sway(config: CellConfig, rate: float, cycles: int) -> JointTrajectory:
    """A slow sinusoid (0.5 Hz, 0.05 rad) on every joint, within all limits."""
    names = tuple(j.name for j in config.joints)
    t = np.arange(cycles) / rate
    w = 2 * math.pi * 0.5
    phase = np.arange(len(names))
    q = 0.05 * np.sin(w * t[:, None] + phase)
    qd = 0.05 * w * np.cos(w * t[:, None] + phase)
    qdd = -0.05 * w * w * np.sin(w * t[:, None] + phase)
    return JointTrajectory(t, q, qd, qdd, names, rate)


def driver_run(config: CellConfig, emu: EmulatorProcess, rate: float, cycles: int):
    drv = DynamixelDriver.from_config(config, emu.port, rate_hz=rate)
    marks: list[int] = []
    traj = sway(config, rate, cycles)
    log = stream(
        drv,
        traj,
        config.joints,  # the bus bytes after the first and the last cycle
        progress=lambda stage, f: marks.append(emu.bytes()) if round(f * len(traj)) in (1, len(traj)) else None,
    )
    return log, (marks[1] - marks[0]) / (log.cycles - 1)


def stock_sdk_rate(config: CellConfig, emu: EmulatorProcess, cycles: int) -> tuple[float, int]:
    """(cycles/s, failed cycles) of the plain SDK loop."""
    port = PortHandler(emu.port)
    assert port.openPort() and port.setBaudRate(config.bus.baudrate)
    ph = Protocol2PacketHandler()
    ids = [j.servo.id for j in config.joints]
    sw = GroupSyncWrite(port, ph, ADDR_GOAL_POSITION, 4)
    sr = GroupSyncRead(port, ph, ADDR_PRESENT_POSITION, 4)
    for i in ids:
        sw.addParam(i, list(u32(2048)))
        sr.addParam(i)
    failed = 0
    t0 = time.perf_counter()
    for k in range(cycles):
        for i in ids:
            sw.changeParam(i, list(u32(2048 + (k % 20))))
        if sw.txPacket() != COMM_SUCCESS or sr.txRxPacket() != COMM_SUCCESS:
            failed += 1
    elapsed = time.perf_counter() - t0
    port.closePort()
    return cycles / elapsed, failed


def codec_bytes_per_cycle(n_servos: int, hardware_check_every: int = 10) -> float:
    """The same cycle from the independent codec (no stuffing needed for these values)."""
    ids = bytes(range(1, n_servos + 1))
    write = p2.packet(
        p2.BROADCAST_ID,
        p2.INST_SYNC_WRITE,
        bytes([ADDR_GOAL_POSITION, 0, 4, 0]) + b"".join(bytes([i]) + u32(2048) for i in ids),
    )
    read = len(p2.packet(p2.BROADCAST_ID, p2.INST_SYNC_READ, bytes([ADDR_PRESENT_POSITION, 0, 4, 0]) + ids))
    position = read + n_servos * len(p2.status_packet(1, 0, u32(2048)))
    hardware = read + n_servos * len(p2.status_packet(1, 0, b"\x00"))
    return len(write) + position + hardware / hardware_check_every


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cycles", type=int, default=2000, help="cycles per as-fast-as-possible run")
    args = parser.parse_args()

    config = load_config(builtin_config_dir() / "wire_cell.toml")
    ids = [j.servo.id for j in config.joints]
    emu = EmulatorProcess(ids, config.bus.baudrate)
    fast, per_cycle, p50, p99, rt_rate, stock, cycle_p50, cycle_p99 = [], [], [], [], [], [], [], []
    stock_failed = 0
    try:
        for _ in range(args.repeat):
            log, nbytes = driver_run(config, emu, 10_000.0, args.cycles)
            assert log.ended == "completed", log.ended
            fast.append(log.summary()["achieved_rate_hz"])
            per_cycle.append(nbytes)
            cycle_ms = 1e3 * np.diff(log.t)
            cycle_p50.append(float(np.percentile(cycle_ms, 50)))
            cycle_p99.append(float(np.percentile(cycle_ms, 99)))
            log, _ = driver_run(config, emu, 500.0, 1000)
            s = log.summary()
            rt_rate.append(s["achieved_rate_hz"])
            p50.append(s["jitter_p50_ms"])
            p99.append(s["jitter_p99_ms"])
            rate, failed = stock_sdk_rate(config, emu, args.cycles)
            stock.append(rate)
            stock_failed += failed
    finally:
        emu.close()

    med = statistics.median
    bytes_per_cycle = med(per_cycle)
    delay_s = len(ids) * config.bus.return_delay_us * 1e-6
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(
        f"# streaming {len(ids)} servos on the emulator (median of {args.repeat} runs; "
        f"return delay {config.bus.return_delay_us} us; load average {load} on {os.cpu_count()} CPUs)\n"
    )
    print(
        f"bytes per cycle on the wire: {bytes_per_cycle:.1f} counted by the emulator, "
        f"{codec_bytes_per_cycle(len(ids)):.1f} from the packet sizes of drivers.protocol2\n"
    )
    print("| loop | cycles/s | p50 jitter (ms) | p99 jitter (ms) | vs driver |")
    print("|---|---|---|---|---|")
    driver_rate = med(fast)
    print(
        f"| driver, as fast as possible (cycle time p50 {med(cycle_p50):.3f} ms, p99 {med(cycle_p99):.3f} ms) "
        f"| {driver_rate:.0f} | - | - | 1.00 |"
    )
    print(f"| driver, 500 Hz real time | {med(rt_rate):.1f} | {med(p50):.3f} | {med(p99):.3f} | - |")
    print(
        f"| stock SDK sync write + sync read ({stock_failed} failed cycles) | {med(stock):.0f} | - | - | "
        f"{med(stock) / driver_rate:.2f} |"
    )
    for baud in (1_000_000, 4_000_000):
        limit = 1.0 / (bytes_per_cycle * 10 / baud + delay_s)
        print(
            f"| bus limit {baud / 1e6:.0f} Mbps ({bytes_per_cycle:.1f} bytes/cycle) | {limit:.0f} | - | - | "
            f"{limit / driver_rate:.2f} |"
        )


if __name__ == "__main__":
    main()
