#!/usr/bin/python3
"""rostest: hbvs_servo with interaction_depth current on a scene with relief, hbvs_sim's depth camera
(noise, holes). A desired image without its depth is refused; one taken from the camera takes the
depth of its frame, ~status counts the readings missing, ~save_desired_image writes the depth beside
the image and ~load_desired_image reads it back; from a moderate offset the loop ends converged
within 1 mm and 0.1 deg of the goal."""
import math
import os
import sys
import tempfile
import unittest

import rospy
import rostest
from sensor_msgs.msg import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import PositioningRun  # noqa: E402

REFERENCE = [0.0, 0.0, -0.8, 0.0, 0.0, 0.0]


class TestDepth(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('test_servo_depth')
        cls.pr = PositioningRun()
        cls.start = rospy.get_param('~start')

    def test_1_a_desired_image_without_its_depth_is_refused(self):
        run = self.pr
        run.move(REFERENCE, set_reference=True)
        r = run.set_desired(image=run.last_image)
        self.assertFalse(r.success)
        self.assertIn("needs the desired image's depth", r.message)

    def test_2_the_desired_image_from_the_camera_takes_its_depth(self):
        run = self.pr
        run.take_desired(REFERENCE, mode='next_frame')
        run.start_srv(True)
        run.wait_frames(3)
        s = run.wait_status(lambda s: s.iteration >= 2)
        run.start_srv(False)
        self.assertEqual(s.state_name, 'servoing', s.message)
        # 5 % of the depth camera's 8x8 blocks are holes (hbvs_sim ~depth_holes)
        self.assertGreater(s.depth_missing, 0.02)
        self.assertLess(s.depth_missing, 0.10)

    def test_3_saved_and_loaded_with_its_depth(self):
        run = self.pr
        path = os.path.join(tempfile.mkdtemp(), 'desired.png')
        r = run.save_desired(path=path)
        self.assertTrue(r.success, r.message)
        depth = os.path.join(os.path.dirname(path), 'desired_depth.png')
        self.assertIn(depth, r.message)
        self.assertTrue(os.path.getsize(depth) > 1000)
        r = run.load_desired(path=path)
        self.assertTrue(r.success, r.message)
        os.remove(depth)
        r = run.load_desired(path=path)
        self.assertFalse(r.success)
        self.assertIn('desired_depth.png', r.message)

    def test_4_converges_from_moderate_offset(self):
        run = self.pr
        run.take_desired(REFERENCE, mode='next_frame')
        res = run.servo(self.start, time_limit=60.0, wall_limit=240.0)
        print('[depth current] %s' % res)
        self.assertTrue(res['converged'], res)
        self.assertLessEqual(res['translation_error_mm'], 1.0)
        self.assertLessEqual(res['rotation_error_deg'], 0.1)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_depth', TestDepth)
