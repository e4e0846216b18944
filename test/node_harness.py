"""Helpers of the cross-process node tests: child processes and an in-process probe node.

* :class:`Proc` starts a console command with the WHOLE environment of
  ``make_ros_env`` (the ROS wheels need their LD_LIBRARY_PATH), logs to files
  and is always ended (SIGINT, then SIGTERM/SIGKILL) by :meth:`Proc.stop`.
* :class:`Probe` is an rclpy node in the test process, on its own Context with
  the same ROS_DOMAIN_ID; it records messages and waits on the ROS graph
  (``count_publishers`` / ``count_subscribers``) or on predicates by spinning,
  never by fixed sleeps.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile


class Proc:
    def __init__(self, name, cmd, env, log_dir):
        self.name = name
        self.out_path = os.path.join(str(log_dir), f'{name}.log')
        self._out = open(self.out_path, 'w')
        self.p = subprocess.Popen([str(c) for c in cmd], env=env, stdout=self._out,
                                  stderr=subprocess.STDOUT, start_new_session=True)

    def alive(self):
        return self.p.poll() is None

    def log(self):
        if not self._out.closed:
            self._out.flush()
        with open(self.out_path) as fh:
            return fh.read()

    def stop(self, timeout=10.0):
        """SIGINT (a clean Ctrl-C), escalating; returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.p.poll() is not None:
                break
            try:
                self.p.send_signal(sig)
            except ProcessLookupError:
                break
            try:
                self.p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                continue
        self._out.close()
        return self.p.returncode


class Probe:
    def __init__(self, domain_id, name='probe', use_sim_time=False):
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(domain_id))
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages = {}

    def record(self, msg_type, topic, qos=None, keep=None):
        buf = self.messages.setdefault(topic, [])

        def cb(msg):
            buf.append((time.monotonic(), msg))
        self.node.create_subscription(msg_type, topic, cb, qos or QoSProfile(depth=1000))
        return buf

    def spin_until(self, predicate, timeout, procs=()):
        """Spin until predicate() is true; False on timeout; raises if a proc died."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
            for p in procs:
                if not p.alive():
                    raise AssertionError(f'{p.name} exited with {p.p.returncode}:\n{p.log()}')
        return predicate()

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_publishers(self, topic, n=1, timeout=30.0, procs=()):
        return self.spin_until(lambda: self.node.count_publishers(topic) >= n, timeout, procs)

    def wait_subscribers(self, topic, n=1, timeout=30.0, procs=()):
        return self.spin_until(lambda: self.node.count_subscribers(topic) >= n, timeout, procs)

    def close(self):
        try:
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.context)


def node_cmd(venv_bin, *params, exe='gyro_node'):
    cmd = [venv_bin / exe, '--ros-args']
    for p in params:
        cmd += ['-p', p]
    return cmd


def diag_values(msg, part):
    for s in msg.status:
        if s.name.endswith(': ' + part):
            return s, {kv.key: kv.value for kv in s.values}
    return None, {}
