"""The NXT backend against a fake brick that checks the exact direct-command bytes.

nxt-python's ``Brick`` talks to any object with ``send``, ``recv`` and ``close``; the fake below
records every packet, answers GET_OUTPUT_STATE (0x06) and RESET_POSITION (0x0A) the way the
firmware does, and moves its motors toward their tacho limits a fixed number of degrees per
poll. Packet layout (LEGO NXT Direct Commands, Appendix 2): byte 0 = 0x00 (direct, reply
wanted) or 0x80 (no reply); byte 1 = opcode; SET_OUTPUT_STATE = port, power (s8), mode
(0x01 ON | 0x02 BRAKE | 0x04 REGULATED), regulation (0x01 speed), turn ratio (s8), run state
(0x20 running), tacho limit (u32 little-endian).
"""
import math
import struct
from collections import deque

import pytest

import nxt.brick
import nxt.locator

from pointloc.errors import DeviceError
from pointloc.robot import FloorMap, NxtCar, NxtRobot, Pose2D, plan_course, wrap_angle


class FakeNxt:
    """A fake NXT link: records sent packets and simulates motors A, B, C."""

    type = "usb"
    bsize = 60

    def __init__(self, deg_per_poll=1000, overshoot=0, fail_on_recv=None, blocked=False):
        self.sent = []
        self.replies = deque()
        self.rotation = {0: 0, 1: 0, 2: 0}
        self.target = {0: None, 1: None, 2: None}
        self.state = {p: (0, 0x00, 0x00, 0, 0x00, 0) for p in range(3)}
        self.deg_per_poll = deg_per_poll
        self.overshoot = overshoot
        self.fail_on_recv = fail_on_recv  # fail on the n-th recv (1-based)
        self.blocked = blocked
        self.n_recv = 0
        self.closed = False

    def send(self, data):
        data = bytes(data)
        self.sent.append(data)
        typ, op = data[0], data[1]
        if op == 0x04:
            port, power, mode, reg, turn, run, limit = struct.unpack("<BbBBbBI", data[2:12])
            self.state[port] = (power, mode, reg, turn, run, limit)
            if power != 0 and limit > 0 and run == 0x20:
                self.target[port] = self.rotation[port] + int(math.copysign(limit, power))
            else:
                self.target[port] = None
        elif op == 0x06:
            port = data[2]
            tgt = self.target[port]
            if tgt is not None and not self.blocked:
                step = self.deg_per_poll if tgt > self.rotation[port] else -self.deg_per_poll
                if abs(tgt - self.rotation[port]) <= self.deg_per_poll:
                    self.rotation[port] = tgt + int(math.copysign(self.overshoot, step))
                    self.target[port] = None
                    p, m, r, t, _, lim = self.state[port]
                    self.state[port] = (p, m, r, t, 0x00, lim)  # run state idle
                else:
                    self.rotation[port] += step
            p, m, r, t, run, lim = self.state[port]
            rot = self.rotation[port]
            self.replies.append(bytes([0x02, 0x06, 0x00]) + struct.pack("<BbBBbBIiii", port, p, m, r, t, run, lim, rot, rot, rot))
        elif op == 0x0A:
            self.replies.append(bytes([0x02, 0x0A, 0x00]))
        elif typ & 0x80 == 0:
            raise AssertionError(f"unexpected command {data.hex()}")

    def recv(self):
        self.n_recv += 1
        if self.fail_on_recv is not None and self.n_recv >= self.fail_on_recv:
            raise OSError("USB link lost")
        return self.replies.popleft()

    def close(self):
        self.closed = True

    def set_commands(self):
        return [p for p in self.sent if p[1] == 0x04]


def get_state(port):
    return bytes([0x00, 0x06, port])


def set_state(port, power, mode, reg, run, limit):
    return bytes([0x80, 0x04, port]) + struct.pack("<bBBbBI", power, mode, reg, 0, run, limit)


BRAKE_B = bytes.fromhex("800401000701002000000000")  # B, power 0, ON|BRAKE|REGULATED, speed, running, no limit
BRAKE_C = bytes.fromhex("800402000701002000000000")


def no_sleep(_s):
    return None


def test_drive_sends_exact_bytes_and_counts_encoders():
    fake = FakeNxt(deg_per_poll=1000)
    robot = NxtRobot(fake, NxtCar(), sleep=no_sleep)
    robot.drive(1.0)  # 1 m / (pi * 0.056 m / 360 deg) = 2046.3 -> 2046 motor degrees
    assert round(1.0 / NxtCar().metres_per_motor_deg) == 2046
    drive_b = bytes.fromhex("8004014b07010020fe070000")  # B, power 75, ON|BRAKE|REGULATED, speed, running
    drive_c = bytes.fromhex("8004024b07010020fe070000")
    assert drive_b == set_state(1, 75, 0x07, 0x01, 0x20, 2046)
    expected = [get_state(1), get_state(2), drive_b, drive_c] + [get_state(1), get_state(2)] * 3
    assert fake.sent == expected
    assert robot.motions[-1].measured_deg == (2046, 2046)
    assert robot.odometry.x == pytest.approx(0.0, abs=1e-9)
    assert robot.odometry.z == pytest.approx(1.0, abs=0.5e-3)


def test_turn_sends_opposite_powers_and_the_tacho_limit():
    fake = FakeNxt(deg_per_poll=500)
    robot = NxtRobot(fake, NxtCar(), sleep=no_sleep)
    robot.turn(math.radians(90))  # arc = pi/2 * 0.06 m = 0.0942 m = 192.9 motor degrees
    left = bytes.fromhex("800401ce07010020c1000000")   # B, power -50, limit 193
    right = bytes.fromhex("8004023207010020c1000000")  # C, power +50, limit 193
    assert fake.set_commands() == [left, right]
    assert fake.sent[:4] == [get_state(1), get_state(2), left, right]
    assert robot.motions[-1].measured_deg == (-193, 193)
    assert abs(math.degrees(wrap_angle(robot.odometry.heading - math.pi))) < 0.3  # 90 + 90 deg


def test_stop_brakes_both_motors():
    fake = FakeNxt()
    robot = NxtRobot(fake, NxtCar(), sleep=no_sleep)
    robot.stop()
    assert fake.sent == [BRAKE_B, BRAKE_C]


def test_other_ports_and_reversed_motors():
    fake = FakeNxt()
    robot = NxtRobot(fake, NxtCar(left_port="A", right_port="C", reverse=True, power=60), sleep=no_sleep)
    robot.drive(0.1)  # 204.6 -> 205 degrees, power -60 because the motors are mounted backwards
    assert fake.set_commands() == [set_state(0, -60, 0x07, 0x01, 0x20, 205), set_state(2, -60, 0x07, 0x01, 0x20, 205)]
    assert robot.motions[-1].measured_deg == (205, 205)  # counters ran backwards: flipped back
    assert robot.odometry.z == pytest.approx(0.1, abs=0.5e-3)


def test_link_error_stops_the_motors_and_raises_device_error():
    fake = FakeNxt(deg_per_poll=100, fail_on_recv=4)  # 2 start reads, 1 poll read, then lost
    robot = NxtRobot(fake, NxtCar(), sleep=no_sleep)
    with pytest.raises(DeviceError, match="link"):
        robot.drive(0.5)
    assert fake.sent[-2:] == [BRAKE_B, BRAKE_C]


def test_interrupt_stops_the_motors():
    fake = FakeNxt(deg_per_poll=100)
    calls = []

    def sleep(_s):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt

    robot = NxtRobot(fake, NxtCar(), sleep=sleep)
    with pytest.raises(KeyboardInterrupt):
        robot.drive(0.5)
    assert fake.sent[-2:] == [BRAKE_B, BRAKE_C]
    assert fake.target[1] is None and fake.target[2] is None  # the fake saw both motors stop


def test_blocked_motor_times_out_and_stops():
    fake = FakeNxt(blocked=True)
    robot = NxtRobot(fake, NxtCar(), sleep=no_sleep, poll_s=0.1, timeout_s=0.5)
    with pytest.raises(DeviceError, match="did not finish"):
        robot.drive(0.2)
    polls = [p for p in fake.sent if p[1] == 0x06]
    assert len(polls) == 2 + 2 * 5  # start reads, then 5 polls of both motors
    assert fake.sent[-2:] == [BRAKE_B, BRAKE_C]


def test_execute_plan_sends_the_planned_degrees():
    car = NxtCar()
    plan = plan_course((0.3, 1.5), FloorMap(circles=[[0.1, 0.8, 0.1]]), car, Pose2D(), standoff_m=0.2)
    assert plan.method == "astar"
    fake = FakeNxt(deg_per_poll=700, overshoot=0)
    robot = NxtRobot(fake, car, sleep=no_sleep)
    ex = robot.execute(plan, correct=False)
    limits = [(struct.unpack("<b", p[3:4])[0], struct.unpack("<I", p[8:12])[0]) for p in fake.set_commands()]
    expected = []
    for s in plan.steps:
        for left, right, power in ((*s.turn_motor_deg, car.turn_power), (*s.drive_motor_deg, car.power)):
            for deg in (left, right):
                if left or right:
                    if deg:
                        expected.append((int(math.copysign(power, deg)), abs(deg)))
    assert limits == expected
    end = plan.end_pose()
    assert ex.source == "odometry"
    assert ex.final_pose.x == pytest.approx(end.x, abs=1e-9) and ex.final_pose.z == pytest.approx(end.z, abs=1e-9)
    assert ex.arrival_error_m < 2e-3


def test_execute_with_overshoot_corrects_from_the_encoders():
    car = NxtCar()
    plan = plan_course((0.6, 1.6), FloorMap(), car, standoff_m=0.25)
    fake = FakeNxt(deg_per_poll=900, overshoot=3)  # every move stops 3 degrees past its limit
    ex = NxtRobot(fake, car, sleep=no_sleep).execute(plan)
    assert all(abs(m.measured_deg[0]) == abs(m.commanded_deg[0]) + 3 for m in ex.motions)
    assert ex.arrival_error_m < 3e-3  # the drive was aimed from the turn's counted overshoot
    blind = NxtRobot(FakeNxt(deg_per_poll=900, overshoot=3), car, sleep=no_sleep).execute(plan, correct=False)
    assert blind.arrival_error_m > 0.02  # 1.4 degrees of heading error over 1.5 m


def test_close_lets_motors_coast_and_closes_the_link():
    fake = FakeNxt()
    NxtRobot(fake, NxtCar(), sleep=no_sleep).close()
    assert fake.sent == [bytes.fromhex("800401000000000000000000"), bytes.fromhex("800402000000000000000000")]
    assert fake.closed


def test_connect_wraps_found_brick_and_reports_missing_brick(monkeypatch):
    fake = FakeNxt()
    monkeypatch.setattr(nxt.locator, "find", lambda **kw: nxt.brick.Brick(fake))
    robot = NxtRobot.connect(NxtCar(), sleep=no_sleep)
    robot.stop()
    assert fake.sent == [BRAKE_B, BRAKE_C]

    def none(**kw):
        raise nxt.locator.BrickNotFoundError("no brick found")

    monkeypatch.setattr(nxt.locator, "find", none)
    with pytest.raises(DeviceError, match="no NXT brick found"):
        NxtRobot.connect()
