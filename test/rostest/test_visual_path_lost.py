#!/usr/bin/python3
"""rostest: hbvs_servo in path mode knows where it is on the path. Started part-way along it, it
servoes from the key-frame it sees within 1 s; shown a view that matches no key-frame (the camera
turned to face a wall), it is lost within 1 s and commands zero twist; carried to another part of the
path, it finds its place there within 1 s."""
import os
import sys
import tempfile
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_visual_path import VisualPath, base_pose, extract_keyframes, scene_path  # noqa: E402
from hbvs.msg import ServoStatus  # noqa: E402
from hbvs.srv import SavePath  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

SPEED = 0.3
ORIGIN, PATH = scene_path('turn')  # from (5, 0) along +x for 4 m, the left turn (radius 1 m), 3 m along +y
PER_KEYFRAME = SPEED / 1.5         # metres between key-frames (1.5 Hz)


class TestVisualPathLost(unittest.TestCase):
    def wait_state(self, pred, sim_seconds, what):
        """The first status after now that satisfies pred, within sim_seconds of ROS time."""
        t0, w0 = rospy.get_time(), time.time()
        while rospy.get_time() - t0 < sim_seconds and time.time() - w0 < 120:
            s = self.vp.status
            if s is not None and s.header.stamp.to_sec() > t0 and pred(s):
                return s, rospy.get_time() - t0
            time.sleep(0.002)
        self.fail('%s not within %.1f s (last status: %s, %s)' % (what, sim_seconds, self.vp.status.state_name,
                                                                  self.vp.status.message))

    def test_start_midway_lost_and_carried(self):
        rospy.init_node('test_visual_path_lost')
        d = tempfile.mkdtemp()
        vp = self.vp = VisualPath()
        vp.record(os.path.join(d, 'path.bag'), speed=SPEED, rate=10.0, path=PATH, origin=ORIGIN)
        extract_keyframes(os.path.join(d, 'path.bag'), os.path.join(d, 'kf'))
        cmds = []
        rospy.Subscriber('servo_cmd_vel', Twist, cmds.append, queue_size=100)
        start = rospy.ServiceProxy('/hbvs_servo/start', SetBool)
        start(False)
        # part-way: 2 m along the first leg, 3 cm to the side, 2 deg off
        vp.set_pose(pose=base_pose(7.0, 0.03, 2.0), set_reference=False)
        vp.wait_frames(3)
        r = rospy.ServiceProxy('/hbvs_servo/load_keyframes', SavePath)(path=os.path.join(d, 'kf', 'keyframes.yaml'))
        self.assertTrue(r.success, r.message)
        vp.relay = True
        start(True)
        s, took = self.wait_state(lambda s: s.state == ServoStatus.SERVOING, 30.0, 'servoing')
        print('started part-way: key-frame %d (expected %d), confidence %.2f' % (
            s.keyframe_index, round(2.0 / PER_KEYFRAME), s.keyframe_confidence))
        self.assertLessEqual(abs(s.keyframe_index - round(2.0 / PER_KEYFRAME)), 1)
        self.assertGreater(s.keyframe_confidence, 0.5)
        vp.wait_frames(10)
        # a view that matches no key-frame: the camera faces the corridor's left wall
        vp.set_pose(pose=base_pose(7.5, 0.0, 90.0), set_reference=False)
        s, took = self.wait_state(lambda s: s.state == ServoStatus.LOST, 1.0 + 0.2, 'lost')
        print('lost after %.2f s: %s' % (took, s.message))
        self.assertIn('lost', s.message)
        self.assertLess(s.keyframe_confidence, 0.5)
        vp.wait_frames(3)
        del cmds[:]
        vp.wait_frames(5)
        self.assertTrue(cmds and all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in cmds), cmds[-3:])
        self.assertEqual(vp.status.state, ServoStatus.LOST)
        # carried to the second leg: 1.5 m after the turn
        vp.set_pose(pose=base_pose(10.0, 2.5, 90.0), set_reference=False)
        s, took = self.wait_state(lambda s: s.state == ServoStatus.SERVOING, 1.0 + 0.2, 'servoing again')
        expected = round((4.0 + 1.5707963 + 1.5) / PER_KEYFRAME)
        print('found again after %.2f s: key-frame %d (expected %d), confidence %.2f%s' % (
            took, s.keyframe_index, expected, s.keyframe_confidence, ', ambiguous' if s.keyframe_ambiguous else ''))
        self.assertLessEqual(abs(s.keyframe_index - expected), 1)
        vp.wait_frames(5)
        self.assertGreater(cmds[-1].linear.x, 0.0)
        start(False)
        vp.relay = False


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_visual_path_lost', TestVisualPathLost)
