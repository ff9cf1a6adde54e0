#!/usr/bin/python3
"""rostest: hbvs_servo + hbvs_sim (lockstep) close the loop from a moderate offset; the final
ground-truth pose error must be <= 1 mm and <= 0.1 deg. Also exercises the three ways of
giving the desired image: supplied image, next camera frame, and a file."""
import math
import os
import sys
import tempfile
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import PositioningRun  # noqa: E402

REFERENCE = [0.0, 0.0, -0.8, 0.0, 0.0, 0.0]


class TestClosedLoop(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('test_servo_closed_loop')
        cls.pr = PositioningRun()
        cls.feature = rospy.get_param('~feature')
        cls.start = rospy.get_param('~start')

    def test_1_desired_from_supplied_image(self):
        run = self.pr
        run.take_desired(REFERENCE, mode='supplied')
        run.start_srv(True)
        run.wait_frames(3)
        s = run.wait_status(lambda s: s.iteration >= 2)
        run.start_srv(False)
        self.assertEqual(s.cost, 0.0, 'same pose, same image: zero cost')
        # an image of the wrong size is refused, with a message that says so
        bad = Image(width=10, height=10, encoding='bgr8', step=30, data=bytes(300))
        r = run.set_desired(image=bad)
        self.assertFalse(r.success)
        self.assertIn('10x10', r.message)

    def test_2_desired_from_file(self):
        run = self.pr
        path = os.path.join(tempfile.mkdtemp(), 'desired.png')
        r = run.save_desired(path=path)
        self.assertTrue(r.success, r.message)
        self.assertTrue(os.path.getsize(path) > 1000)
        r = run.load_desired(path=path)
        self.assertTrue(r.success, r.message)
        r = run.load_desired(path=path + '.missing')
        self.assertFalse(r.success)
        self.assertIn('cannot read', r.message)
        run.start_srv(True)
        run.wait_frames(3)
        s = run.wait_status(lambda s: s.iteration >= 2)
        run.start_srv(False)
        self.assertEqual(s.cost, 0.0, 'the file holds the same desired image (PNG is lossless)')

    def test_3_converges_from_moderate_offset(self):
        run = self.pr
        run.take_desired(REFERENCE, mode='next_frame')
        res = run.servo(self.start, time_limit=60.0, wall_limit=240.0)
        print('[%s] %s' % (self.feature, res))
        self.assertTrue(res['converged'], res)
        self.assertLessEqual(res['translation_error_mm'], 1.0)
        self.assertLessEqual(res['rotation_error_deg'], 0.1)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_closed_loop', TestClosedLoop)
