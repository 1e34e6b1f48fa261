"""drivers.protocol2: CRC-16 and packets against the ROBOTIS e-Manual examples, stuffing, receiving."""

from __future__ import annotations

import pytest
from dynamixel_sdk import Protocol2PacketHandler
from hypothesis import given
from hypothesis import strategies as st

from drivers import protocol2 as p2

# Packets printed in the ROBOTIS e-Manual, "Protocol 2.0" (instruction and status examples).
EMANUAL = [
    # PING ID 1
    (bytes.fromhex("FF FF FD 00 01 03 00 01 19 4E"), (1, p2.INST_PING, b"")),
    # READ Present Position (132), 4 bytes, ID 1
    (bytes.fromhex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"), (1, p2.INST_READ, bytes([0x84, 0, 4, 0]))),
    # WRITE Goal Position (116) = 512, ID 1
    (
        bytes.fromhex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
        (1, p2.INST_WRITE, bytes([0x74, 0, 0, 2, 0, 0])),
    ),
    # SYNC WRITE Goal Position: ID 1 = 150, ID 2 = 170
    (
        bytes.fromhex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"),
        (0xFE, p2.INST_SYNC_WRITE, bytes([0x74, 0, 4, 0, 1, 0x96, 0, 0, 0, 2, 0xAA, 0, 0, 0])),
    ),
    # SYNC READ Present Position of IDs 1, 2
    (
        bytes.fromhex("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
        (0xFE, p2.INST_SYNC_READ, bytes([0x84, 0, 4, 0, 1, 2])),
    ),
]
EMANUAL_STATUS = [
    # status of the PING: model 1030 (0x0406), firmware 0x26
    (bytes.fromhex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"), (1, 0, bytes([0x06, 0x04, 0x26]))),
    # status of the READ: present position 166
    (bytes.fromhex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"), (1, 0, bytes([0xA6, 0, 0, 0]))),
]


@pytest.mark.parametrize("raw, fields", EMANUAL)
def test_instruction_packets_match_emanual(raw, fields):
    assert p2.packet(*fields) == raw
    assert p2.crc16(raw[:-2]) == raw[-2] | raw[-1] << 8


@pytest.mark.parametrize("raw, fields", EMANUAL_STATUS)
def test_status_packets_match_emanual(raw, fields):
    assert p2.status_packet(*fields) == raw


@given(st.binary(min_size=0, max_size=300))
def test_crc_matches_sdk_table_implementation(data):
    # independent implementations: bitwise here, the SDK's 256-entry table there
    assert p2.crc16(data) == Protocol2PacketHandler().updateCRC(0, list(data), len(data))


def test_stuffing_examples():
    assert p2.stuff(bytes.fromhex("03 74 00 FF FF FD 00")) == bytes.fromhex("03 74 00 FF FF FD FD 00")
    assert p2.stuff(bytes.fromhex("FF FF FD FD")) == bytes.fromhex("FF FF FD FD FD")
    assert p2.stuff(bytes.fromhex("FF FD FF FD")) == bytes.fromhex("FF FD FF FD")
    assert p2.unstuff(bytes.fromhex("FF FF FD FD FD")) == bytes.fromhex("FF FF FD FD")


@given(st.lists(st.sampled_from([0x00, 0xFD, 0xFF, 0x01]), max_size=60).map(bytes))
def test_stuffing_round_trip_and_no_header_left(body):
    stuffed = p2.stuff(body)
    assert p2.unstuff(stuffed) == body
    # after stuffing, every FF FF FD is followed by the inserted FD
    i = stuffed.find(b"\xff\xff\xfd")
    while i >= 0:
        assert stuffed[i + 3 : i + 4] == b"\xfd"
        i = stuffed.find(b"\xff\xff\xfd", i + 4)


@given(st.lists(st.sampled_from([0x00, 0xFD, 0xFF, 0x12]), max_size=40).map(bytes), st.integers(1, 7))
def test_reader_decodes_stuffed_packets_fed_in_pieces(params, chunk):
    raw = b"\x00\x13" + p2.packet(3, p2.INST_WRITE, params) + p2.packet(4, p2.INST_PING)
    reader = p2.PacketReader()
    got = []
    for k in range(0, len(raw), chunk):
        reader.feed(raw[k : k + chunk])
        got.extend(reader.packets())
    assert [(g.id, g.instruction, g.params, g.crc_ok) for g in got] == [
        (3, p2.INST_WRITE, params, True),
        (4, p2.INST_PING, b"", True),
    ]


def test_reader_abandons_packet_with_unstuffed_header_inside():
    # what the stock SDK sends for a write whose data holds FF FF FD 00: the receiver sees a
    # new header in the middle and the write is lost
    body = bytes([p2.INST_WRITE, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00])
    length = len(body) + 2
    head = p2.HEADER + bytes([1, length, 0])
    crc = p2.crc16(head + body)
    raw = head + body + bytes([crc & 0xFF, crc >> 8])
    reader = p2.PacketReader(gap_reset_s=0.002)
    reader.feed(raw, now=0.0)
    assert not [g for g in reader.packets() if g.crc_ok]
    # the next transaction, after the sender's reply timeout, is received normally
    reader.feed(p2.packet(2, p2.INST_PING), now=0.010)
    assert [(g.id, g.instruction, g.crc_ok) for g in reader.packets()] == [(2, p2.INST_PING, True)]


def test_reader_flags_bad_crc():
    raw = bytearray(p2.packet(1, p2.INST_PING))
    raw[-1] ^= 0x01
    reader = p2.PacketReader()
    reader.feed(bytes(raw))
    (pkt,) = list(reader.packets())
    assert not pkt.crc_ok


def test_signed_conversion():
    assert p2.to_signed(4294967291, 4) == -5
    assert p2.to_signed(2048, 4) == 2048
    assert p2.to_signed(0xFFFF, 2) == -1
    assert p2.u32(-5) == bytes([0xFB, 0xFF, 0xFF, 0xFF])
