#!/usr/bin/env python3
"""A railcosim contact participant in Python: linear Kalker creep forces of one wheel.

It speaks the railcosim protocol over iceoryx2 (PyPI package `iceoryx2`) and computes the
same model as `railcosim_contact::linear` (see its module docs for the equations), so that

    railcosim run single-wheelset --replace contact.1="python3 examples/python/linear_contact.py"

gives the same histories as the built-in contact process. It takes part in the settle phase
before the run (it answers every exchange the launcher's Settle opens) as in the steps. The
launcher hands the run over in
environment variables (RAILCOSIM_RUN_ID, RAILCOSIM_ROLE, RAILCOSIM_SCENARIO, RAILCOSIM_RUN_DIR,
RAILCOSIM_CONTACTS). It rings vehicle and track after every result and knows no step board:
it speaks `run.transport = "iceoryx2-events"`, which the launcher chooses for a replaced role
unless the scenario names another transport (docs/coupling.md).

--protocol-version N makes it claim another protocol version (to test the handshake).
"""

import argparse
import math
import os
import sys
import time
import tomllib

import iceoryx2 as iox2

import railcosim_protocol as P


def rotation(yaw, roll):
    """R_A = Rz(yaw) Rx(roll) as rows."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cx, sx = math.cos(roll), math.sin(roll)
    rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]]
    rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]]
    return [[sum(rz[i][k] * rx[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(m, v):
    return [m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


class LinearCreep:
    def __init__(self, section):
        self.conicity = float(section.get("conicity", 0.2))
        self.r0 = float(section.get("rolling_radius", 0.46))
        self.b = float(section.get("half_gauge", 0.75))
        self.f11 = float(section.get("f11", 1.0e7))
        self.f22 = float(section.get("f22", 1.0e7))
        self.flange_clearance = float(section.get("flange_clearance", 9.0e-3))
        self.flange_stiffness = float(section.get("flange_stiffness", 1.0e8))

    def flange_force(self, side, y_rel):
        """Lateral force of the flange stop (see processes/contact/src/linear.rs)."""
        overlap = side * y_rel - self.flange_clearance
        if overlap > 0.0 and self.flange_stiffness > 0.0:
            return -side * self.flange_stiffness * overlap
        return 0.0

    def solve(self, contact, wheel, rail, speed, out):
        side = 1.0 if contact % 2 == 0 else -1.0
        r_a = rotation(wheel.angles[0], wheel.angles[1])
        o = list(wheel.origin)
        so = matvec(r_a, list(wheel.section_origin))
        y_rel = o[1] + so[1] - (side * self.b + rail.displacement[1])
        r = self.r0 + side * self.conicity * y_rel
        arm = matvec(r_a, [0.0, side * self.b, -r])
        p = [o[i] + arm[i] for i in range(3)]
        spin = matvec(r_a, [0.0, wheel.spin_rate, 0.0])
        omega = [wheel.angular_velocity[i] + spin[i] for i in range(3)]
        rel = [p[i] - o[i] for i in range(3)]
        w = cross(omega, rel)
        v_w = [wheel.velocity[i] + w[i] for i in range(3)]
        slip = [v_w[i] - rail.velocity[i] for i in range(3)]
        e_x = matvec(r_a, [1.0, 0.0, 0.0])
        e_y = matvec(r_a, [0.0, 1.0, 0.0])
        xi = dot(slip, e_x) / speed
        eta = dot(slip, e_y) / speed
        fx = -self.f11 * xi
        fy = -self.f22 * eta
        flange = self.flange_force(side, y_rel)
        for i in range(3):
            out.force[i] = e_x[i] * fx + e_y[i] * fy
            out.reference_point[i] = p[i]
            out.patches[0].point[i] = p[i]
        out.force[1] += flange
        out.contact = contact
        out.n_patches = 1
        pa = out.patches[0]
        pa.normal[2] = 1.0
        pa.fx, pa.fy = fx, fy
        pa.creepage[0], pa.creepage[1] = xi, eta
        pa.rolling_radius = r
        if flange != 0.0:
            fl = out.patches[1]
            for i in range(3):
                fl.point[i] = p[i]
            fl.normal[0], fl.normal[1], fl.normal[2] = 0.0, -side, 0.0
            fl.normal_force = abs(flange)
            fl.rolling_radius = r
            out.n_patches = 2


class Participant:
    def __init__(self, version):
        self.version = version
        self.run_id = int(os.environ["RAILCOSIM_RUN_ID"], 16)
        self.role = os.environ["RAILCOSIM_ROLE"]
        self.contact = int(self.role.split(".")[1])
        self.layout = P.layout_hash(version)
        prefix = P.service_prefix(self.run_id)
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new("railcosim-%s-%016x-py" % (self.role, self.run_id)))
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        self.status = self.pubsub(prefix + "/status", P.Status, P.MAX_STATUS_PUBLISHERS, P.STATUS_BUFFER).publisher_builder().create()
        self.control = self.pubsub(prefix + "/control", P.Control).subscriber_builder().create()
        self.launcher_bell = self.event(prefix + "/wake/launcher").notifier_builder().create()
        self.listener = self.event(prefix + "/wake/" + self.role).listener_builder().create()
        self.say(P.STATUS_HELLO, 0, "")
        self.result_pub = self.pubsub(prefix + "/contact/%d" % self.contact, P.ContactResult).publisher_builder().create()
        self.wheels = self.pubsub(prefix + "/wheel_states", P.WheelStates).subscriber_builder().create()
        self.rails = self.pubsub(prefix + "/rail_states", P.RailStates).subscriber_builder().create()
        self.bells = [self.event(prefix + "/wake/" + r).notifier_builder().create() for r in ("vehicle", "track")]
        self.held = {"wheel": None, "rail": None}

    def pubsub(self, name, t, publishers=P.MAX_PUBLISHERS, buffer=P.BUFFER):
        return (
            self.node.service_builder(iox2.ServiceName.new(name))
            .publish_subscribe(t)
            .max_publishers(publishers)
            .max_subscribers(P.MAX_SUBSCRIBERS)
            .max_nodes(P.MAX_NODES)
            .subscriber_max_buffer_size(buffer)
            .history_size(0)
            .enable_safe_overflow(True)
            .open_or_create()
        )

    def event(self, name):
        return (
            self.node.service_builder(iox2.ServiceName.new(name))
            .event()
            .max_notifiers(P.MAX_NOTIFIERS)
            .max_listeners(P.MAX_LISTENERS)
            .max_nodes(P.MAX_NODES)
            .open_or_create()
        )

    def say(self, kind, step, text):
        s = P.Status()
        s.magic = P.MAGIC
        s.protocol_version = self.version
        s.kind = kind
        s.layout_hash = self.layout
        s.run_id = self.run_id
        s.role = P.role_code(self.role)
        s.pid = os.getpid()
        s.step = step
        data = text.encode()[:240]
        for i, b in enumerate(data):
            s.message[i] = b
        self.status.send_copy(s)
        self.launcher_bell.notify()

    def wait(self):
        self.listener.timed_wait(iox2.Duration.from_millis(20))

    def control_command(self):
        sample = self.control.receive()
        if sample is None:
            return None
        c = sample.payload().contents
        if c.protocol_version != self.version:
            raise SystemExit(
                "railcosim-py %s: the launcher speaks protocol version %d, this participant speaks %d"
                % (self.role, c.protocol_version, self.version)
            )
        return (c.command, c.steps)

    def await_start(self, model):
        """Ready, then the launcher's Settle (answer its exchanges) and Start; returns the steps."""
        self.say(P.STATUS_READY, 0, "")
        while True:
            cmd = self.control_command()
            if cmd is not None:
                if cmd[0] == P.COMMAND_START:
                    return cmd[1]
                if cmd[0] == P.COMMAND_SETTLE:
                    start = self.settle(model)
                    if start is not None:
                        return start
                    continue
                raise SystemExit("railcosim-py %s: the launcher stopped the run before it started" % self.role)
            self.wait()

    def settle(self, model):
        """The settle phase: solve exchange k (step SETTLE_STEP_BASE + k) until Start; returns
        Start's step count."""
        for k in range(1 << 62):
            step = P.SETTLE_STEP_BASE + k
            got = self.take_both(step)
            if isinstance(got, int):
                return got
            self.answer(model, got[0], got[1], step)
        return None

    def receive(self, sub, kind, held):
        """The next message of a subscriber: one held from the settle phase first."""
        if self.held.get(held) is not None:
            msg, self.held[held] = self.held[held], None
            return msg
        s = sub.receive()
        return None if s is None else kind.from_buffer_copy(s.payload().contents)

    def take_both(self, step):
        """Wheel and rail states of `step`, or Start's step count if the settle phase ends first.

        A settle message left over when the run has begun is dropped; a message of the run that
        arrives while a settle exchange is awaited is held for the run (the launcher's Start,
        which preceded it, is then in the control queue)."""
        settling = P.is_settle_step(step)
        wheel = rail = None
        while wheel is None or rail is None:
            for name, sub, kind in (("wheel", self.wheels, P.WheelStates), ("rail", self.rails, P.RailStates)):
                if (wheel if name == "wheel" else rail) is not None:
                    continue
                msg = self.receive(sub, kind, name)
                if msg is None:
                    continue
                if P.is_settle_step(msg.header.step) != settling:
                    if settling:
                        self.held[name] = msg
                    continue
                self.check(msg.header, step, name + " states")
                if name == "wheel":
                    wheel = msg
                else:
                    rail = msg
            if wheel is None or rail is None:
                cmd = self.control_command()
                if cmd is not None and cmd[0] == P.COMMAND_STOP:
                    raise SystemExit("railcosim-py %s: stopped by the launcher" % self.role)
                if cmd is not None and cmd[0] == P.COMMAND_START and settling:
                    return cmd[1]
                if not any(self.held.values()):
                    self.wait()
        return (wheel, rail)

    def answer(self, model, wheel, rail, step):
        result = P.ContactResult()
        ctypes_clear(result)
        model.solve(self.contact, wheel.wheels[self.contact], rail.rails[self.contact], wheel.speed, result)
        h = result.header
        h.protocol_version = self.version
        h.sender = P.role_code(self.role)
        h.layout_hash = self.layout
        h.run_id = self.run_id
        h.step = step
        h.send_time_ns = P.monotonic_ns()
        self.result_pub.send_copy(result)
        for b in self.bells:
            b.notify()

    def check(self, header, step, what):
        if header.protocol_version != P.PROTOCOL_VERSION or header.run_id != self.run_id or header.step != step:
            raise SystemExit(
                "railcosim-py %s: %s: expected version %d, run %016x, step %d; received version %d, run %016x, step %d"
                % (self.role, what, P.PROTOCOL_VERSION, self.run_id, step, header.protocol_version, header.run_id, header.step)
            )

    def run(self, model):
        steps = self.await_start(model)
        for n in range(steps):
            wheel, rail = self.take_both(n)
            self.answer(model, wheel, rail, n)
        self.say(P.STATUS_DONE, steps, "")
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            cmd = self.control_command()
            if cmd is not None and cmd[0] == P.COMMAND_STOP:
                break
            self.wait()


def ctypes_clear(s):
    import ctypes

    ctypes.memset(ctypes.addressof(s), 0, ctypes.sizeof(s))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocol-version", type=int, default=P.PROTOCOL_VERSION)
    args = ap.parse_args()
    with open(os.environ["RAILCOSIM_SCENARIO"], "rb") as f:
        scenario = tomllib.load(f)
    section = scenario.get("contact", {})
    if section.get("model", "linear") != "linear":
        sys.exit("railcosim-py: only contact.model = 'linear' is implemented here, not %r" % section.get("model"))
    participant = Participant(args.protocol_version)
    participant.run(LinearCreep(section))


if __name__ == "__main__":
    main()
