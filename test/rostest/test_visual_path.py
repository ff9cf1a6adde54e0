#!/usr/bin/python3
"""rostest: following a recorded path reaches every key-frame in order, ends within 0.15 m of the
recorded end with a lateral deviation of at most 0.2 m, under 60 % illumination and an occluder,
and the servo reports the key-frame index in its status. Replayed open loop into a second servo,
the recorded bag walks that servo through every key-frame in order and turns it left in the turn."""
import math
import os
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_visual_path import VisualPath, extract_keyframes, scene_path  # noqa: E402
from hbvs.msg import ServoStatus  # noqa: E402
from hbvs.srv import SavePath  # noqa: E402

SPEED = 0.3
ORIGIN, PATH = scene_path('turn')  # the corridor's turn (config/scenes/corridor.yaml), from x = 5


class TestVisualPath(unittest.TestCase):
    def test_follow_recorded_path(self):
        rospy.init_node('test_visual_path')
        self.assertEqual(rospy.get_param('/hbvs_servo/forward_speed'), SPEED)  # the recording speed
        d = tempfile.mkdtemp()
        vp = VisualPath()
        rec = vp.record(os.path.join(d, 'path.bag'), speed=SPEED, rate=10.0, path=PATH, origin=ORIGIN)
        self.assertGreater(rec['frames'], 250)
        extract_keyframes(os.path.join(d, 'path.bag'), os.path.join(d, 'kf'))
        n = len(yaml.safe_load(open(os.path.join(d, 'kf', 'keyframes.yaml')))['keyframes'])
        self.assertGreater(n, 35)  # 8.6 m at 0.3 m/s and 1.5 Hz: 43, and the last image
        res = vp.follow(os.path.join(d, 'kf'), start=(5.0, 0.05, 3.0), illumination=0.6, occluder=True,
                        time_limit=120.0)
        log = os.path.join(d, 'follow.csv')
        vp.write_log(log)  # kept for a failure's post-mortem
        print(res, log)
        self.assertEqual(res['keyframes'], n)
        self.assertEqual(res['keyframes_reached'], n)
        self.assertTrue(res['in_order'], vp.kf_seq)
        self.assertEqual(vp.kf_seq, list(range(n)))  # every key-frame, one after the other
        self.assertLess(res['final_position_error_m'], 0.15)
        self.assertLess(res['max_lateral_deviation_m'], 0.2)

        # Replay: the bag's camera stream into /replay/hbvs_servo (path mode, autostart), open loop.
        statuses = []
        rospy.Subscriber('/replay/hbvs_servo/status', ServoStatus, statuses.append, queue_size=1000)
        rospy.wait_for_service('/replay/hbvs_servo/load_keyframes', 30)
        r = rospy.ServiceProxy('/replay/hbvs_servo/load_keyframes', SavePath)(
            path=os.path.join(d, 'kf', 'keyframes.yaml'))
        self.assertTrue(r.success, r.message)
        play = subprocess.run(['rosbag', 'play', '--rate', '2', '--delay', '1', os.path.join(d, 'path.bag'),
                               '--topics', '/image_raw', '/camera_info',
                               '/image_raw:=/replay/image_raw', '/camera_info:=/replay/camera_info'],
                              capture_output=True, text=True, timeout=120)
        self.assertEqual(play.returncode, 0, play.stderr)
        time.sleep(0.5)
        servoing = [s for s in statuses if s.state == ServoStatus.SERVOING]
        self.assertGreater(len(servoing), 0.8 * rec['frames'])  # frames dropped by the replay are few
        kf = [s.keyframe_index for s in servoing]
        self.assertTrue(all(b - a in (0, 1) for a, b in zip(kf, kf[1:])), kf)
        self.assertGreaterEqual(kf[-1], n - 2)
        turn = [s.command.angular.z for s in servoing if 20 <= s.keyframe_index <= 25]  # s = 4.2 .. 5.25 m
        print("replay: %d servoing frames of %d, last key-frame %d of %d, mean yaw rate in the turn %.3f rad/s" % (
            len(servoing), rec["frames"], kf[-1], n, sum(turn) / len(turn)))
        self.assertGreater(sum(turn) / len(turn), 0.15)  # the recorded turn: 0.3 rad/s


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_visual_path', TestVisualPath)
