"""ThrottledLog: one message per key and period, suppressed calls never reach the logger."""
import time

from gyro_sim_ros.ros.throttled_log import ThrottledLog


class Sink:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(('warning', text))

    def error(self, text):
        self.lines.append(('error', text))


def test_one_message_per_key_and_period():
    sink = Sink()
    log = ThrottledLog(sink, period_s=0.05)
    for k in range(100):
        log.warning('a', f'a {k}')
        log.error('b', f'b {k}')
    assert sink.lines == [('warning', 'a 0'), ('error', 'b 0')]
    time.sleep(0.06)
    log.warning('a', 'again')
    log.warning('a', 'suppressed')
    assert sink.lines[-1] == ('warning', 'again') and len(sink.lines) == 3

