#!/usr/bin/python3
"""rostest: Pioneer mode. Only the rotation is servoed: every cmd_vel has linear.x equal to the
configured forward speed, angular.z varying, everything else exactly zero; and the yaw offset
from the desired view shrinks."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import PositioningRun  # noqa: E402


class TestPioneer(unittest.TestCase):
    def test_rotation_only(self):
        rospy.init_node('test_servo_pioneer')
        cmds = []
        rospy.Subscriber('cmd_vel', Twist, lambda m: cmds.append(m))
        run = PositioningRun()
        speed = rospy.get_param('/hbvs_servo/forward_speed')
        # desired view: robot at the origin facing +x (pose is T_world_base: x, y, yaw)
        run.take_desired([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        run.move([0.0, 0.0, 0.0, 0.0, 0.0, 8.0])  # 8 deg yaw offset
        yaw0 = run.error.rotation
        del cmds[:]
        run.start_srv(True)
        run.wait_frames(45)  # 1.5 s of simulated time at 30 Hz
        run.start_srv(False)
        yaw1 = run.error.rotation
        moving = [c for c in cmds if c.linear.x != 0.0]
        self.assertGreater(len(moving), 30)
        for c in moving:
            self.assertAlmostEqual(c.linear.x, speed, places=12)
            self.assertEqual((c.linear.y, c.linear.z, c.angular.x, c.angular.y), (0.0, 0.0, 0.0, 0.0))
        wz = [c.angular.z for c in moving]
        self.assertGreater(max(wz) - min(wz), 1e-4, 'angular.z must vary')
        self.assertLess(min(wz), 0.0, 'turning right (negative yaw rate) to undo a +8 deg yaw')
        print('yaw error %.2f deg -> %.2f deg' % (math.degrees(yaw0), math.degrees(yaw1)))
        self.assertLess(yaw1, 0.5 * yaw0)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_pioneer', TestPioneer)
