"""drivers.emulator: the real dynamixel_sdk talking to the pty servo bus."""

from __future__ import annotations

import select
import signal
import subprocess
import sys
import time

import pytest
from dynamixel_sdk import GroupBulkRead, GroupSyncRead, GroupSyncWrite, PortHandler, Protocol2PacketHandler
from dynamixel_sdk.robotis_def import COMM_RX_CORRUPT, COMM_RX_TIMEOUT, COMM_SUCCESS

from drivers import protocol2 as p2
from drivers.dynamixel import MonotonicPortHandler, StuffingPacketHandler
from drivers.emulator import ServoEmulator, run_emulator
from drivers.protocol2 import (
    ADDR_BAUD,
    ADDR_GOAL_POSITION,
    ADDR_HARDWARE_ERROR,
    ADDR_OPERATING_MODE,
    ADDR_PRESENT_POSITION,
    ADDR_PROFILE_VELOCITY,
    ADDR_RETURN_DELAY,
    ADDR_TORQUE_ENABLE,
)

pytestmark = pytest.mark.emulator


@pytest.fixture
def bus():
    with ServoEmulator([1, 2, 3]) as emu:
        port = MonotonicPortHandler(emu.port, reply_overhead_ms=20.0)
        assert port.openPort() and port.setBaudRate(1_000_000)
        yield emu, port, StuffingPacketHandler()
        port.closePort()


def test_stock_port_handler_opens_the_pty_and_sets_baud():
    with ServoEmulator([1]) as emu:
        port = PortHandler(emu.port)
        assert port.openPort()
        assert port.setBaudRate(1_000_000) and port.setBaudRate(4_000_000)
        model, result, error = Protocol2PacketHandler().ping(port, 1)
        assert (model, result, error) == (1020, COMM_SUCCESS, 0)
        port.closePort()


def test_ping_read_write(bus):
    emu, port, ph = bus
    assert ph.ping(port, 2)[:2] == (1020, COMM_SUCCESS)
    assert ph.ping(port, 9)[1] == COMM_RX_TIMEOUT
    assert ph.read1ByteTxRx(port, 1, ADDR_RETURN_DELAY) == (250, COMM_SUCCESS, 0)  # factory default
    assert ph.write1ByteTxRx(port, 1, ADDR_RETURN_DELAY, 0) == (COMM_SUCCESS, 0)
    assert ph.read4ByteTxRx(port, 1, ADDR_PRESENT_POSITION) == (2048, COMM_SUCCESS, 0)
    assert [(w.servo_id, w.address, w.value) for w in emu.writes] == [(1, ADDR_RETURN_DELAY, 0)]


def test_access_rules(bus):
    emu, port, ph = bus
    assert ph.write1ByteTxRx(port, 1, ADDR_TORQUE_ENABLE, 1) == (COMM_SUCCESS, 0)
    # EEPROM is locked while torque is on; read-only registers refuse writes
    assert ph.write1ByteTxRx(port, 1, ADDR_OPERATING_MODE, 4) == (COMM_SUCCESS, p2.ERR_ACCESS)
    assert ph.write4ByteTxRx(port, 1, ADDR_PRESENT_POSITION, 7) == (COMM_SUCCESS, p2.ERR_ACCESS)
    # position mode: goal beyond the max position limit (4095)
    assert ph.write4ByteTxRx(port, 1, ADDR_GOAL_POSITION, 5000) == (COMM_SUCCESS, p2.ERR_DATA_LIMIT)
    assert emu.goal_writes(1) == []


def test_motion_toward_goal_at_profile_velocity(bus):
    emu, port, ph = bus
    ph.write4ByteTxRx(port, 1, ADDR_PROFILE_VELOCITY, 100)  # 22.9 rpm = 1563 ticks/s
    ph.write1ByteTxRx(port, 1, ADDR_TORQUE_ENABLE, 1)
    ph.write4ByteTxRx(port, 1, ADDR_GOAL_POSITION, 3048)
    time.sleep(0.2)
    pos, _, _ = ph.read4ByteTxRx(port, 1, ADDR_PRESENT_POSITION)
    speed = 100 * 0.229 / 60 * 4096  # ticks/s, closed form of the unit
    # the travel time on the emulator's own clock (goal write to read), not the test's: a
    # loaded machine delays the packets, not the servo's motion between them
    with emu.lock:
        t_goal = [w.t for w in emu.writes if w.servo_id == 1 and w.address == ADDR_GOAL_POSITION][-1]
        t_read = emu.servos[1].last_update
    assert t_read - t_goal >= 0.2  # the reply to the write came before the sleep
    assert abs(pos - min(2048 + speed * (t_read - t_goal), 3048)) <= 0.5 + 1e-9
    moving = ph.read1ByteTxRx(port, 1, 122)[0]
    with emu.lock:
        assert moving == int(abs(3048 - emu.servos[1].position) > 0.5)
    assert ph.read4ByteTxRx(port, 2, ADDR_PRESENT_POSITION)[0] == 2048  # torque off: does not move


def test_control_table_registers(bus):
    emu, port, ph = bus
    assert ph.read2ByteTxRx(port, 1, 0) == (1020, COMM_SUCCESS, 0)  # model number XM430-W350
    assert ph.read1ByteTxRx(port, 2, 7) == (2, COMM_SUCCESS, 0)  # ID
    assert ph.read1ByteTxRx(port, 1, ADDR_OPERATING_MODE) == (3, COMM_SUCCESS, 0)  # position mode
    assert ph.read1ByteTxRx(port, 1, 146) == (35, COMM_SUCCESS, 0)  # present temperature, °C
    assert ph.write1ByteTxRx(port, 1, 65, 1) == (COMM_SUCCESS, 0)  # LED on
    assert ph.read1ByteTxRx(port, 1, 65) == (1, COMM_SUCCESS, 0)
    assert ph.write4ByteTxRx(port, 1, 108, 17) == (COMM_SUCCESS, 0)  # profile acceleration
    assert ph.read4ByteTxRx(port, 1, 108) == (17, COMM_SUCCESS, 0)
    # moving toward a lower goal at profile velocity 50 (0.229 rpm units): present velocity -50
    ph.write4ByteTxRx(port, 1, ADDR_PROFILE_VELOCITY, 50)
    ph.write1ByteTxRx(port, 1, ADDR_TORQUE_ENABLE, 1)
    ph.write4ByteTxRx(port, 1, ADDR_GOAL_POSITION, 0)
    time.sleep(0.02)
    velocity, result, _ = ph.read4ByteTxRx(port, 1, 128)
    assert result == COMM_SUCCESS and p2.to_signed(velocity, 4) == -50
    assert ph.read1ByteTxRx(port, 1, 122)[0] == 1  # moving


def test_id_change_and_reboot_keeps_eeprom(bus):
    emu, port, ph = bus
    assert ph.write1ByteTxRx(port, 3, 7, 9) == (COMM_SUCCESS, 0)  # the reply still comes from ID 3
    assert ph.ping(port, 3)[1] == COMM_RX_TIMEOUT and ph.ping(port, 9)[:2] == (1020, COMM_SUCCESS)
    assert ph.write1ByteTxRx(port, 9, ADDR_RETURN_DELAY, 0) == (COMM_SUCCESS, 0)
    assert ph.write1ByteTxRx(port, 9, ADDR_TORQUE_ENABLE, 1) == (COMM_SUCCESS, 0)
    assert ph.reboot(port, 9) == (COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 9, ADDR_TORQUE_ENABLE)[0] == 0  # RAM back to power-on values
    assert ph.read1ByteTxRx(port, 9, ADDR_RETURN_DELAY)[0] == 0  # EEPROM kept
    assert ph.read1ByteTxRx(port, 9, 7)[0] == 9


def test_sync_write_sync_read_bulk_read(bus):
    emu, port, ph = bus
    sw = GroupSyncWrite(port, ph, ADDR_GOAL_POSITION, 4)
    for i, goal in ((1, 100), (2, 200), (3, 4000)):
        sw.addParam(i, list(p2.u32(goal)))
    assert sw.txPacket() == COMM_SUCCESS
    emu.drain()  # no reply to wait for: let the bus thread catch up
    assert [emu.register(i, ADDR_GOAL_POSITION) for i in (1, 2, 3)] == [100, 200, 4000]
    sr = GroupSyncRead(port, ph, ADDR_GOAL_POSITION, 4)
    for i in (1, 2, 3):
        sr.addParam(i)
    assert sr.txRxPacket() == COMM_SUCCESS
    assert [sr.getData(i, ADDR_GOAL_POSITION, 4) for i in (1, 2, 3)] == [100, 200, 4000]
    br = GroupBulkRead(port, ph)
    br.addParam(1, ADDR_GOAL_POSITION, 4)
    br.addParam(3, ADDR_RETURN_DELAY, 1)
    assert br.txRxPacket() == COMM_SUCCESS
    assert br.getData(1, ADDR_GOAL_POSITION, 4) == 100 and br.getData(3, ADDR_RETURN_DELAY, 1) == 250


def test_sync_read_getdata_is_unsigned(bus):
    """Trap 2: a Present Position of -5 reads as 4294967291 through GroupSyncRead.getData."""
    emu, port, ph = bus
    emu.set_position(2, -5)
    sr = GroupSyncRead(port, ph, ADDR_PRESENT_POSITION, 4)
    sr.addParam(2)
    assert sr.txRxPacket() == COMM_SUCCESS
    assert sr.getData(2, ADDR_PRESENT_POSITION, 4) == 2**32 - 5
    assert p2.to_signed(sr.getData(2, ADDR_PRESENT_POSITION, 4), 4) == -5


def test_stuffing_trap_end_to_end():
    """Trap 1 on the bus: a legal extended-mode goal -131073 (bytes FF FF FD FF) is lost with
    the stock packet handler and arrives with the fixed one."""
    with ServoEmulator([1]) as emu:
        port = MonotonicPortHandler(emu.port, reply_overhead_ms=20.0)
        port.openPort()
        for ph in (Protocol2PacketHandler(), StuffingPacketHandler()):
            assert ph.write1ByteTxRx(port, 1, ADDR_OPERATING_MODE, 4) == (COMM_SUCCESS, 0)
        stock = Protocol2PacketHandler().write4ByteTxRx(port, 1, ADDR_GOAL_POSITION, -131073 & 0xFFFFFFFF)
        assert stock[0] == COMM_RX_TIMEOUT and emu.goal_writes(1) == []
        time.sleep(0.01)  # let the confused receiver time out
        fixed = StuffingPacketHandler().write4ByteTxRx(port, 1, ADDR_GOAL_POSITION, -131073 & 0xFFFFFFFF)
        assert fixed == (COMM_SUCCESS, 0) and emu.goal_writes(1) == [-131073]
        port.closePort()


def test_status_packets_are_stuffed(bus):
    """A Present Position of -131073 (bytes FF FF FD FF) goes out stuffed and reads back."""
    emu, port, ph = bus
    emu.set_position(1, -131073)
    sent_before = emu.bytes_out
    value, result, error = ph.read4ByteTxRx(port, 1, ADDR_PRESENT_POSITION)
    assert (p2.to_signed(value, 4), result, error) == (-131073, COMM_SUCCESS, 0)
    emu.drain()
    assert emu.bytes_out - sent_before == 15 + 1  # a 4-byte status packet plus the stuffed FD


def test_reply_faults(bus):
    emu, port, ph = bus
    emu.inject(1, "drop")
    assert ph.ping(port, 1)[1] == COMM_RX_TIMEOUT
    assert ph.ping(port, 1)[1] == COMM_SUCCESS
    emu.inject(1, "corrupt_crc")
    assert ph.ping(port, 1)[1] == COMM_RX_CORRUPT
    emu.inject(1, "late", delay=0.05)
    assert ph.ping(port, 1)[1] == COMM_RX_TIMEOUT  # 20 ms timeout < 50 ms
    time.sleep(0.06)
    emu.inject(2, "silent")
    assert ph.ping(port, 2)[1] == COMM_RX_TIMEOUT
    emu.clear_faults()
    assert ph.ping(port, 2)[1] == COMM_SUCCESS


def test_timeout_of_a_missing_reply_stock_vs_fixed():
    """Trap 3 on the bus: a servo that does not answer costs the stock PortHandler
    2 × LATENCY_TIMER + 2 = 34 ms; the fixed handler gives up after its reply overhead."""
    with ServoEmulator([1]) as emu:
        emu.inject(1, "silent")
        elapsed, timeout_ms = {}, {}
        for name, port in (("stock", PortHandler(emu.port)), ("fixed", MonotonicPortHandler(emu.port, 2.0))):
            assert port.openPort() and port.setBaudRate(1_000_000)
            t0 = port.getCurrentTime()  # each handler's own clock, in ms: the
            assert StuffingPacketHandler().ping(port, 1)[1] == COMM_RX_TIMEOUT
            elapsed[name] = port.getCurrentTime() - t0  # stock one waits on time.time()
            port.setPacketTimeout(11)  # what txRxPacket sets for a ping
            timeout_ms[name] = port.packet_timeout
            port.closePort()
    # lower bounds only (a loaded machine can make a wait longer, never shorter): each handler
    # waited out its own timeout on its own clock — the stock one's is the wall clock, which a
    # time service may slew or step, so timing it on perf_counter could find it a little short
    assert timeout_ms["stock"] >= 34.0 > 5.0 > timeout_ms["fixed"]
    assert elapsed["stock"] >= timeout_ms["stock"] and elapsed["fixed"] >= timeout_ms["fixed"]


def test_hardware_error_alert_and_reboot(bus):
    emu, port, ph = bus
    ph.write1ByteTxRx(port, 3, ADDR_TORQUE_ENABLE, 1)
    emu.inject(3, "hardware_error", bits=0x20)
    data, result, error = ph.read1ByteTxRx(port, 3, ADDR_HARDWARE_ERROR)
    assert (data, result) == (0x20, COMM_SUCCESS) and error & p2.ERR_ALERT
    assert ph.read1ByteTxRx(port, 3, ADDR_TORQUE_ENABLE)[0] == 0  # shut down
    assert ph.reboot(port, 3) == (COMM_SUCCESS, p2.ERR_ALERT)
    time.sleep(0.01)
    assert ph.read1ByteTxRx(port, 3, ADDR_HARDWARE_ERROR) == (0, COMM_SUCCESS, 0)


def test_broadcast_ping_lists_the_bus(bus):
    emu, port, ph = bus
    found, result = ph.broadcastPing(port)
    assert result == COMM_SUCCESS and sorted(found) == [1, 2, 3]
    assert all(v[0] == 1020 for v in found.values())


def test_bad_crc_instruction_gets_crc_error_status(bus):
    emu, port, ph = bus
    raw = bytearray(p2.packet(1, p2.INST_PING))
    raw[-1] ^= 0x55
    port.clearPort()
    port.writePort(bytes(raw))
    port.setPacketTimeout(20)
    rx, result = ph.rxPacket(port, False)
    assert result == COMM_SUCCESS and rx[8] == p2.ERR_CRC


def _interruptible() -> None:
    """In the child, SIGINT as at a terminal: a test run started in the background (``cmd &``
    from a script) passes on SIGINT ignored, and Python then installs no KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_wireplan_emulate_standalone_prints_port_and_stops_on_ctrl_c():
    proc = subprocess.Popen(
        [sys.executable, "-m", "planner.cli", "emulate", "--ids", "1,2,3", "--baudrate", "4000000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_interruptible,
    )
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 20.0)
        assert ready, "no port path printed"
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/")
        port = MonotonicPortHandler(path, reply_overhead_ms=50.0)
        assert port.openPort() and port.setBaudRate(4_000_000)
        ph = StuffingPacketHandler()
        assert [ph.ping(port, i)[:2] for i in (1, 2, 3)] == [(1020, COMM_SUCCESS)] * 3
        assert ph.ping(port, 4)[1] == COMM_RX_TIMEOUT
        assert ph.read1ByteTxRx(port, 2, ADDR_BAUD) == (6, COMM_SUCCESS, 0)  # 4 Mbps in the e-Manual table
        port.closePort()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 0, err


def test_run_emulator_rejects_unknown_baud_rate():
    with pytest.raises(ValueError, match="57600"):
        run_emulator([1], baudrate=1234, announce=print)
