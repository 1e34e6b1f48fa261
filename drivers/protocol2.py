"""Dynamixel Protocol 2.0 packet codec: CRC-16, byte stuffing, instruction/status packets.

Wire format (ROBOTIS e-Manual, "Protocol 2.0")::

    FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAM ... | CRC_L CRC_H

``LEN`` counts the bytes after itself (instruction + parameters + 2 CRC bytes) *after*
stuffing; the CRC covers everything from the first header byte to the last parameter, also
after stuffing. Stuffing: wherever ``FF FF FD`` appears from the instruction onwards, an
extra ``FD`` is inserted (``FF FF FD FD``); the receiver removes it. Status packets use
instruction ``0x55`` followed by an error byte (bit 7 = hardware alert, bits 0-6 = error
number).

It also names the X-series control-table addresses used by the driver and the emulator.

This module is independent of ``dynamixel_sdk`` (its CRC is computed bit by bit, not from
the SDK's table) so tests can use it as a reference for the SDK and for the emulator.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from planner.calibration import EXTENDED_POSITION_MODE as EXTENDED_POSITION_MODE  # Operating Mode values
from planner.calibration import POSITION_MODE as POSITION_MODE  # (address 11), re-exported

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
MAX_ID = 0xFC

MAX_PACKET = 1024  # bytes, as the SDK's RXPACKET_MAX_LEN
INST_PING = 0x01
INST_READ = 0x02
INST_WRITE = 0x03
INST_REBOOT = 0x08
INST_STATUS = 0x55
INST_SYNC_READ = 0x82
INST_SYNC_WRITE = 0x83
INST_BULK_READ = 0x92

#: Status error numbers (bits 0-6 of the status error byte) and the alert bit.
ERR_RESULT_FAIL = 0x01
ERR_INSTRUCTION = 0x02
ERR_CRC = 0x03
ERR_DATA_RANGE = 0x04
ERR_DATA_LENGTH = 0x05
ERR_DATA_LIMIT = 0x06
ERR_ACCESS = 0x07
ERR_ALERT = 0x80

#: Hardware Error Status (address 70) bits of the X series.
HARDWARE_ERROR_BITS = {
    0x01: "input voltage error",
    0x04: "overheating error",
    0x08: "motor encoder error",
    0x10: "electrical shock error",
    0x20: "overload error",
}


#: X-series (XM430-W350 / XL430-W250) control-table addresses, Protocol 2.0 (e-Manual).
ADDR_MODEL_NUMBER = 0  # 2 bytes, read-only
ADDR_FIRMWARE = 6  # read-only
ADDR_ID = 7
ADDR_BAUD = 8  # register value, see BAUD_REGISTER
ADDR_RETURN_DELAY = 9  # 2 µs units
ADDR_OPERATING_MODE = 11  # 3 = position, 4 = extended position
ADDR_MAX_POSITION = 48  # 4 bytes, ticks
ADDR_MIN_POSITION = 52  # 4 bytes, ticks
ADDR_TORQUE_ENABLE = 64  # first RAM address; EEPROM (< 64) is writable only with torque off
ADDR_LED = 65
ADDR_HARDWARE_ERROR = 70  # read-only, bits in HARDWARE_ERROR_BITS
ADDR_PROFILE_ACCELERATION = 108  # 4 bytes, 214.577 rev/min² units
ADDR_PROFILE_VELOCITY = 112  # 4 bytes, 0.229 rpm units
ADDR_GOAL_POSITION = 116  # 4 bytes, ticks (signed)
ADDR_MOVING = 122  # read-only
ADDR_PRESENT_VELOCITY = 128  # 4 bytes, 0.229 rpm units (signed), read-only
ADDR_PRESENT_POSITION = 132  # 4 bytes, ticks (signed), read-only
ADDR_PRESENT_TEMPERATURE = 146  # °C, read-only
VELOCITY_UNIT_RPM = 0.229
ACCELERATION_UNIT_RPM2 = 214.577
#: Baud Rate register (address 8) value → bits per second.
BAUD_REGISTER = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000, 7: 4_500_000}


def crc16(data: bytes | bytearray, crc: int = 0) -> int:
    """CRC-16 of Protocol 2.0: polynomial 0x8005, MSB first, initial value 0, no final XOR
    (CRC-16/BUYPASS). Computed bit by bit."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def stuff(body: bytes | bytearray) -> bytes:
    """Insert ``FD`` after every ``FF FF FD`` in ``body`` (instruction + parameters).

    The two bytes before ``body`` on the wire are the length bytes, which can never form
    ``FF FF`` for a legal packet length, so the body is scanned on its own.
    """
    out = bytearray()
    for byte in body:
        out.append(byte)
        if byte == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes | bytearray) -> bytes:
    """Remove the ``FD`` inserted after every ``FF FF FD`` (inverse of :func:`stuff`)."""
    out = bytearray()
    i = 0
    n = len(body)
    while i < n:
        out.append(body[i])
        if (
            body[i] == 0xFD
            and len(out) >= 3
            and out[-2] == 0xFF
            and out[-3] == 0xFF
            and i + 1 < n
            and body[i + 1] == 0xFD
        ):
            i += 1  # skip the stuffed FD
        i += 1
    return bytes(out)


def packet(servo_id: int, instruction: int, params: bytes | bytearray = b"") -> bytes:
    """A complete, stuffed packet with CRC."""
    if not 0 <= servo_id <= 0xFE:
        raise ValueError(f"servo id must be 0..254, got {servo_id}")
    body = stuff(bytes([instruction]) + bytes(params))
    length = len(body) + 2
    head = HEADER + bytes([servo_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


def status_packet(servo_id: int, error: int = 0, params: bytes | bytearray = b"") -> bytes:
    """A status packet (instruction 0x55) with ``error`` byte and ``params``."""
    return packet(servo_id, INST_STATUS, bytes([error]) + bytes(params))


@dataclass(frozen=True)
class Packet:
    """A received packet: id, instruction and unstuffed parameters; ``crc_ok`` whether its CRC matched."""

    id: int
    instruction: int
    params: bytes
    crc_ok: bool = True


class PacketReader:
    """Incremental receiver, modelled on a servo's receive state machine.

    Feed bytes with :meth:`feed`, iterate complete packets with :meth:`packets`. The header
    ``FF FF FD 00`` synchronises; inside a packet, ``FF FF FD FD`` is unstuffed, while an
    unstuffed ``FF FF FD`` followed by anything but ``FD`` is a new header: the packet being
    received is abandoned and reception restarts there (this is why the sender must stuff).
    Packets whose CRC does not match are returned with ``crc_ok=False``. A length above
    :data:`MAX_PACKET` is not a header. Like a servo's receive timeout, a partial packet is
    dropped when the next bytes arrive more than ``gap_reset_s`` seconds later (pass the
    arrival time ``now`` to :meth:`feed`), so a receiver confused by a corrupt packet
    resynchronises at the next transaction.
    """

    def __init__(self, gap_reset_s: float = 0.002) -> None:
        self._buf = bytearray()
        self.gap_reset_s = gap_reset_s
        self._last_feed: float | None = None
        self.discarded = 0  # bytes thrown away while hunting for a header or abandoned packets

    def feed(self, data: bytes, now: float | None = None) -> None:
        if now is not None:
            if self._last_feed is not None and now - self._last_feed > self.gap_reset_s and self._buf:
                self.discarded += len(self._buf)
                self._buf.clear()
            self._last_feed = now
        self._buf.extend(data)

    def packets(self) -> Iterator[Packet]:
        while True:
            pkt = self._next()
            if pkt is None:
                return
            yield pkt

    def _next(self) -> Packet | None:
        buf = self._buf
        while True:
            start = buf.find(HEADER)
            if start < 0:
                keep = 3 if len(buf) >= 3 else len(buf)  # a header may straddle the next feed
                self.discarded += len(buf) - keep
                del buf[: len(buf) - keep]
                return None
            if start:
                self.discarded += start
                del buf[:start]
            if len(buf) < 7:
                return None
            length = buf[5] | (buf[6] << 8)
            total = 7 + length
            if length < 3 or length > MAX_PACKET - 7:
                self.discarded += 1
                del buf[:1]
                continue
            # A header inside the packet (FF FF FD not followed by FD) abandons it.
            restart = _inner_header(buf, total)
            if restart is not None:
                self.discarded += restart
                del buf[:restart]
                continue
            if len(buf) < total:
                return None
            raw = bytes(buf[:total])
            del buf[:total]
            crc_ok = crc16(raw[:-2]) == (raw[-2] | (raw[-1] << 8))
            body = unstuff(raw[7:-2])
            return Packet(raw[4], body[0], body[1:], crc_ok)


def _inner_header(buf: bytearray, total: int) -> int | None:
    """Index of an ``FF FF FD`` lying in the stuffed body ``buf[7:total-2]`` whose next byte
    has arrived and is not ``FD``, else None. (The pattern cannot begin in the length bytes:
    a legal length never reads ``FF FF``; bytes overlapping the CRC are not stuffed.)"""
    end = min(total - 2, len(buf))
    i = buf.find(b"\xff\xff\xfd", 7, end)
    while i >= 0:
        if i + 3 >= len(buf):
            return None
        if buf[i + 3] != 0xFD:
            return i
        i = buf.find(b"\xff\xff\xfd", i + 4, end)
    return None


def u32(value: int) -> bytes:
    """Little-endian 4 bytes of a signed or unsigned 32-bit value."""
    return (value & 0xFFFFFFFF).to_bytes(4, "little")


def to_signed(value: int, size: int) -> int:
    """Interpret an unsigned ``size``-byte register value as two's complement."""
    bits = 8 * size
    value &= (1 << bits) - 1
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


__all__ = [
    "crc16",
    "stuff",
    "unstuff",
    "packet",
    "status_packet",
    "Packet",
    "PacketReader",
    "u32",
    "to_signed",
    "HARDWARE_ERROR_BITS",
]
