#!/usr/bin/python3
"""rostest: hbvs_servo with max_linear_acceleration 0.5 m/s^2, max_angular_acceleration 1.5 rad/s^2 and
ramp_time 0.5 s, on a simulated robot 2 frames late with a 0.1 s velocity lag (hbvs_sim latency_frames,
velocity_time_constant): converged within 1 mm / 0.1 deg, and every published command within the limits
of the one before it (frames 1/30 s apart), the first from rest."""
import math
import os
import sys
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import PositioningRun, smoothness  # noqa: E402

REFERENCE = [0.0, 0.0, -0.8, 0.0, 0.0, 0.0]
DT = 1.0 / 30.0  # config/sim.yaml's rate


class TestCommandLimits(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('test_servo_command_limits')

    def test_limited_commands_on_a_late_lagging_robot(self):
        run = PositioningRun()
        run.take_desired(REFERENCE)
        res = run.servo(rospy.get_param('~start'), time_limit=40.0, wall_limit=240.0)
        rev, jump = smoothness([l[2] for l in run.log], 0.1, 0.3)
        print('[hs, limits, late robot] %s; reversals %s, largest change %.4f m/s %.4f rad/s'
              % (res, rev, max(jump[:3]), max(jump[3:])))
        self.assertEqual(res['state'], 'converged', res)
        self.assertLessEqual(res['translation_error_mm'], 1.0)
        self.assertLessEqual(res['rotation_error_deg'], 0.1)
        self.assertGreater(len(run.log), 20)
        previous = None
        for it, _, v, _, _, _ in run.log:
            lin, ang = math.sqrt(sum(x * x for x in v[:3])), math.sqrt(sum(x * x for x in v[3:]))
            if previous is None:
                if it <= 1:  # the first command, from rest
                    self.assertLessEqual(lin, 0.5 * DT + 1e-6)
                    self.assertLessEqual(ang, 1.5 * DT + 1e-6)
            elif it == previous[0] + 1:  # consecutive frames (a status the test missed is skipped)
                d = [a - b for a, b in zip(v, previous[1])]
                self.assertLessEqual(math.sqrt(sum(x * x for x in d[:3])), 0.5 * DT + 1e-6, 'iteration %d' % it)
                self.assertLessEqual(math.sqrt(sum(x * x for x in d[3:])), 1.5 * DT + 1e-6, 'iteration %d' % it)
            previous = (it, v)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_command_limits', TestCommandLimits)
