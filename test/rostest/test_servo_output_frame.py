#!/usr/bin/python3
"""rostest: with output_frame set, the gantry command is the camera twist (from ~status) expressed
in that frame through tf2: w_b = R w_c, v_b = R v_c + t x w_b."""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Twist
from std_srvs.srv import SetBool

from hbvs.msg import ServoStatus
from hbvs.srv import SetImage, SetPose

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_positioning import pose_from_list  # noqa: E402
from test_sim import quat_to_R  # noqa: E402


class TestOutputFrame(unittest.TestCase):
    def test_command_is_the_camera_twist_in_base_link(self):
        rospy.init_node('test_servo_output_frame')
        pairs = []
        last = {}
        rospy.Subscriber('/servo_cmd', Twist, lambda m: last.__setitem__('cmd', m))

        def on_status(s):
            if s.state == ServoStatus.SERVOING and 'cmd' in last:
                pairs.append((s.camera_velocity, s.command))
        rospy.Subscriber('/hbvs_servo/status', ServoStatus, on_status)
        tf = tf2_ros.Buffer()
        tf2_ros.TransformListener(tf)
        for s in ('/hbvs_sim/set_pose', '/hbvs_servo/set_desired_image', '/hbvs_servo/start'):
            rospy.wait_for_service(s, 30)
        set_pose = rospy.ServiceProxy('/hbvs_sim/set_pose', SetPose)
        set_pose(pose=pose_from_list([0, 0, -0.8, 0, 0, 0]), set_reference=True)
        time.sleep(0.5)
        self.assertTrue(rospy.ServiceProxy('/hbvs_servo/set_desired_image', SetImage)().success)
        time.sleep(0.5)
        # a tilted, shifted camera, so that the transform is not trivial; the simulator does not
        # move (its cmd_vel is not the servo's output here)
        set_pose(pose=pose_from_list([0.03, -0.02, -0.78, 3.0, -2.0, 4.0]), set_reference=False)
        time.sleep(0.5)
        rospy.ServiceProxy('/hbvs_servo/start', SetBool)(True)
        t0 = time.time()
        while len(pairs) < 10 and time.time() - t0 < 20:
            time.sleep(0.05)
        self.assertGreaterEqual(len(pairs), 10)
        t = tf.lookup_transform('base_link', 'camera_optical', rospy.Time(0), rospy.Duration(5)).transform
        R = quat_to_R(t.rotation)
        p = np.array([t.translation.x, t.translation.y, t.translation.z])
        for vc, cmd in pairs[-5:]:
            v = np.array([vc.linear.x, vc.linear.y, vc.linear.z])
            w = np.array([vc.angular.x, vc.angular.y, vc.angular.z])
            self.assertGreater(np.linalg.norm(v) + np.linalg.norm(w), 1e-5)
            wb = R @ w
            vb = R @ v + np.cross(p, wb)
            got_v = np.array([cmd.linear.x, cmd.linear.y, cmd.linear.z])
            got_w = np.array([cmd.angular.x, cmd.angular.y, cmd.angular.z])
            self.assertLess(np.abs(got_w - wb).max(), 1e-9)
            self.assertLess(np.abs(got_v - vb).max(), 1e-9)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_output_frame', TestOutputFrame)
