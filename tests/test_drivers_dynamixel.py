"""drivers.dynamixel without a bus: profile registers, the SDK fixes (the tick mapping: test_calibration)."""

from __future__ import annotations

import math
import os
import time

import pytest
from dynamixel_sdk import PortHandler, Protocol2PacketHandler
from dynamixel_sdk.robotis_def import COMM_SUCCESS

from drivers import protocol2 as p2
from drivers.dynamixel import (
    PTY_LATENCY_MS,
    MonotonicPortHandler,
    StuffingPacketHandler,
    port_latency_ms,
    profile_acceleration_units,
    profile_velocity_units,
)


def test_profile_units():
    # 90 deg/s = 15 rpm = 65.5 units of 0.229 rpm → 66 (rounded up)
    assert profile_velocity_units(math.radians(90)) == 66
    # 360 deg/s² = 1 rev/s² = 3600 rev/min² = 16.78 units of 214.577 rev/min² → 17
    assert profile_acceleration_units(math.radians(360)) == 17


class CapturePort:
    """Stands in for a PortHandler: records what txPacket writes."""

    is_using = False

    def __init__(self):
        self.sent = b""

    def clearPort(self):
        pass

    def writePort(self, packet):
        self.sent = bytes(packet)
        return len(packet)


def _written_write_packet(handler) -> bytes:
    port = CapturePort()
    # WRITE Goal Position = -131073 (0xFFFDFFFF, legal in extended position mode): data FF FF FD FF
    txpacket = [0] * 16
    txpacket[4], txpacket[5], txpacket[6], txpacket[7] = 1, 9, 0, 3
    txpacket[8:14] = [116, 0, *p2.u32(-131073)]
    assert handler.txPacket(port, txpacket) == COMM_SUCCESS
    return port.sent


def test_stock_sdk_sends_unstuffed_packet():
    """Trap 1: txPacket discards addStuffing's result, so FF FF FD goes out unstuffed."""
    sent = _written_write_packet(Protocol2PacketHandler())
    assert sent[7:].find(b"\xff\xff\xfd\xff") >= 0
    reader = p2.PacketReader()
    reader.feed(sent)
    assert not [p for p in reader.packets() if p.crc_ok and p.instruction == p2.INST_WRITE]


def test_fixed_handler_sends_stuffed_packet():
    sent = _written_write_packet(StuffingPacketHandler())
    assert sent == p2.packet(1, p2.INST_WRITE, bytes([116, 0]) + p2.u32(-131073))  # independent codec
    reader = p2.PacketReader()
    reader.feed(sent)
    (pkt,) = list(reader.packets())
    assert pkt.crc_ok and pkt.params == bytes([116, 0]) + p2.u32(-131073)


def test_fixed_handler_unchanged_when_no_stuffing_needed():
    port_a, port_b = CapturePort(), CapturePort()
    for handler, port in ((Protocol2PacketHandler(), port_a), (StuffingPacketHandler(), port_b)):
        tx = [0] * 16
        tx[4:8] = [1, 9, 0, 3]
        tx[8:14] = [116, 0, 0, 2, 0, 0]
        handler.txPacket(port, tx)
    assert port_a.sent == port_b.sent == bytes.fromhex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89")


def test_packet_timeout_is_short_and_monotonic():
    stock = PortHandler("/dev/null")
    stock.tx_time_per_byte = 0.01  # 1 Mbps
    stock.setPacketTimeout(15)
    assert stock.packet_timeout == pytest.approx(0.15 + 34.0)  # trap 3: 2 × LATENCY_TIMER + 2 ms
    fixed = MonotonicPortHandler("/dev/null", reply_overhead_ms=2.0)
    fixed.tx_time_per_byte = 0.01
    fixed.setPacketTimeout(15)
    assert fixed.packet_timeout == pytest.approx(2.15)
    before = time.perf_counter() * 1e3
    now = fixed.getCurrentTime()  # ms on perf_counter: between two reads of it
    assert before <= now <= time.perf_counter() * 1e3


def test_wall_clock_step_does_not_time_out_the_fixed_handler(monkeypatch):
    """Trap 3: the stock timeout runs on time.time(); an NTP step of +1 s mid-transaction makes
    it time out at once, while the fixed handler (perf_counter) keeps waiting."""
    stock, fixed = PortHandler("/dev/null"), MonotonicPortHandler("/dev/null", reply_overhead_ms=2.0)
    for port in (stock, fixed):
        port.tx_time_per_byte = 0.01
        port.setPacketTimeout(15)
    real = time.time
    monkeypatch.setattr(time, "time", lambda: real() + 1.0)
    assert stock.isPacketTimeout()
    assert not fixed.isPacketTimeout()


def test_port_latency():
    master, slave = os.openpty()
    try:
        assert port_latency_ms(os.ttyname(slave)) == PTY_LATENCY_MS  # a process answers: allow for scheduling
    finally:
        os.close(master)
        os.close(slave)
    assert port_latency_ms("/dev/null") == 0.0


def test_any_baud_rate_accepted():
    assert PortHandler("/dev/null").getCFlagBaud(4_500_000) == -1  # trap 4: the SDK refuses 4.5 Mbps
    assert MonotonicPortHandler("/dev/null").getCFlagBaud(4_500_000) == 4_500_000
