#!/usr/bin/python3
"""rostest: hbvs_servo + hbvs_sim (lockstep) with camera noise close the loop from a moderate offset;
the node must say converged (it measured the noise on its idle frames before the start) with a
ground-truth pose error <= 1 mm and <= 0.1 deg."""
import os
import sys
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import PositioningRun  # noqa: E402

REFERENCE = [0.0, 0.0, -0.8, 0.0, 0.0, 0.0]


class TestNoisyCamera(unittest.TestCase):
    def test_converges_and_says_so(self):
        rospy.init_node('test_servo_noisy_camera')
        run = PositioningRun()
        feature = rospy.get_param('~feature')
        run.take_desired(REFERENCE, mode='next_frame')  # a noisy frame, as a real camera's
        res = run.servo(rospy.get_param('~start'), time_limit=40.0, wall_limit=240.0)
        print('[%s, noisy camera] %s' % (feature, res))
        self.assertEqual(res['state'], 'converged', res)
        self.assertTrue(res['converged'], res)
        self.assertLessEqual(res['translation_error_mm'], 1.0)
        self.assertLessEqual(res['rotation_error_deg'], 0.1)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_noisy_camera', TestNoisyCamera)
