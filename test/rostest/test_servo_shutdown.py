#!/usr/bin/python3
"""rostest: SIGINT (Ctrl-C, roslaunch) or SIGTERM while hbvs_servo commands motion: it publishes a
zero twist before it exits, and exits cleanly; the robot is not left with its last command."""
import os
import signal
import subprocess
import sys
import time
import unittest

import roslib.packages
import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_servo_bad_input import Node, image_msg, info_msg, is_zero, texture  # noqa: E402


class TestShutdown(unittest.TestCase):
    def run_and_signal(self, sig):
        exe = roslib.packages.find_node('hbvs', 'hbvs_servo')[0]
        proc = subprocess.Popen([exe, '__ns:=/sig', '__name:=hbvs_servo', 'cmd_vel:=/sig/cmd_vel',
                                 'image_raw:=/sig/image_raw', 'camera_info:=/sig/camera_info'])
        try:
            n = Node('/sig')
            n.info.publish(info_msg())
            time.sleep(0.3)
            self.assertTrue(n.set_desired(image=image_msg(texture(0))).success)
            self.assertTrue(n.start(True).success)
            s, cmd = n.send(image_msg(texture(3)))
            self.assertFalse(is_zero(cmd), 'the node must be commanding motion before the signal: %s' % s.message)
            n.cmds = []
            proc.send_signal(sig)
            code = proc.wait(timeout=10)
            time.sleep(0.3)
            self.assertEqual(code, 0)
            self.assertTrue(n.cmds, 'no twist published on %s' % signal.Signals(sig).name)
            self.assertTrue(is_zero(n.cmds[-1]), 'last twist after %s: %s' % (signal.Signals(sig).name, n.cmds[-1]))
        finally:
            if proc.poll() is None:
                proc.kill()

    def test_sigint(self):
        self.run_and_signal(signal.SIGINT)

    def test_sigterm(self):
        self.run_and_signal(signal.SIGTERM)


if __name__ == '__main__':
    rospy.init_node('test_servo_shutdown')
    rostest.rosrun('hbvs', 'test_servo_shutdown', TestShutdown)
