#!/usr/bin/python3
"""rostest: hbvs_servo + hbvs_sim (lockstep) with camera noise close the loop from a moderate offset;
the node must say converged with a ground-truth pose error <= 1 mm and <= 0.1 deg; and a camera moved
2.5 cm / 4 deg off the goal after that verdict must not go on being called converged: the node (hold:
true) servoes back and says converged at the goal again."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
from hbvs.msg import ServoStatus

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import PositioningRun  # noqa: E402

REFERENCE = [0.0, 0.0, -0.8, 0.0, 0.0, 0.0]


class TestNoisyCamera(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('test_servo_noisy_camera')

    def test_1_converges_and_says_so(self):
        run = PositioningRun()
        feature = rospy.get_param('~feature')
        run.take_desired(REFERENCE, mode='next_frame')  # a noisy frame, as a real camera's
        res = run.servo(rospy.get_param('~start'), time_limit=40.0, wall_limit=240.0)
        print('[%s, noisy camera] %s' % (feature, res))
        self.assertEqual(res['state'], 'converged', res)
        self.assertTrue(res['converged'], res)
        self.assertLessEqual(res['translation_error_mm'], 1.0)
        self.assertLessEqual(res['rotation_error_deg'], 0.1)

    def test_2_a_camera_moved_off_the_goal_is_servoed_back(self):
        run = PositioningRun()
        run.take_desired(REFERENCE, mode='next_frame')
        run.move(rospy.get_param('~start'))
        self.assertTrue(run.start_srv(True).success)
        run.wait_status(lambda s: s.state == ServoStatus.CONVERGED, wall_timeout=120.0)
        moved = [REFERENCE[0] + 0.025, REFERENCE[1], REFERENCE[2], 0.0, 4.0, 0.0]
        run.move(moved)
        t0 = time.time()
        left = run.wait_status(lambda s: s.state == ServoStatus.SERVOING, wall_timeout=20.0)
        print('[noisy camera] moved off the goal: %s after %.2f s (%s)' % (left.state_name, time.time() - t0,
                                                                           left.message))
        back = run.wait_status(lambda s: s.state == ServoStatus.CONVERGED, wall_timeout=120.0)
        run.wait_frames(2)
        e = run.error
        run.start_srv(False)
        print('[noisy camera] back: %s, %.4f mm %.4f deg' % (back.message, 1e3 * e.translation,
                                                               math.degrees(e.rotation)))
        self.assertLessEqual(1e3 * e.translation, 1.0)
        self.assertLessEqual(math.degrees(e.rotation), 0.1)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_noisy_camera', TestNoisyCamera)
