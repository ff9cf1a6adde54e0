#!/usr/bin/python3
"""The key-frame tool samples a bag at the requested rate: count and stamps checked; a missing
topic or bag is an error."""
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import rosbag
import rospy
import yaml
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts', 'hbvs_keyframes.py')


def make_bag(path, seconds=4.0, fps=30.0):
    with rosbag.Bag(path, 'w') as bag:
        for k in range(int(seconds * fps)):
            t = rospy.Time.from_sec(10.0 + k / fps)
            m = Image(height=12, width=16, encoding='mono8', step=16, data=bytes([k % 256]) * (16 * 12))
            m.header.stamp = t
            bag.write('/image_raw', m, t)
            p = PoseStamped()
            p.header.stamp = t
            p.pose.position.x = k / fps
            p.pose.orientation.w = 1.0
            bag.write('/hbvs_sim/camera_pose', p, t)


class TestKeyframes(unittest.TestCase):
    def test_rate_count_stamps_poses(self):
        d = tempfile.mkdtemp()
        bag = os.path.join(d, 'path.bag')
        make_bag(bag)
        out = os.path.join(d, 'kf')
        r = subprocess.run([sys.executable, TOOL, bag, out, '--rate', '1.5'], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        idx = yaml.safe_load(open(os.path.join(out, 'keyframes.yaml')))
        kfs = idx['keyframes']
        stamps = np.array([k['stamp'] for k in kfs])
        # 4 s at 30 fps, one key-frame every >= 1/1.5 s, on frame boundaries: t = 0, 0.667, 1.333, ...
        self.assertEqual(len(kfs), 6)
        self.assertAlmostEqual(stamps[0], 10.0, places=6)
        gaps = np.diff(stamps)
        self.assertTrue(np.all(gaps >= 1 / 1.5 - 1e-6) and np.all(gaps < 1 / 1.5 + 1 / 30.0), gaps)
        self.assertEqual(idx['rate'], 1.5)
        for k in kfs:
            self.assertTrue(os.path.exists(os.path.join(out, k['file'])))
            self.assertAlmostEqual(k['pose'][0], k['stamp'] - 10.0, places=6)  # pose at the image's time
        # other rates
        r = subprocess.run([sys.executable, TOOL, bag, out + '3', '--rate', '3'], capture_output=True, text=True)
        self.assertEqual(len(yaml.safe_load(open(os.path.join(out + '3', 'keyframes.yaml')))['keyframes']), 12)

    def test_errors(self):
        d = tempfile.mkdtemp()
        bag = os.path.join(d, 'path.bag')
        make_bag(bag, seconds=0.5)
        r = subprocess.run([sys.executable, TOOL, bag, d + '/x', '--topic', '/nope'], capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn('/nope not in', r.stderr)
        r = subprocess.run([sys.executable, TOOL, d + '/missing.bag', d + '/y'], capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn('no such bag', r.stderr)


if __name__ == '__main__':
    import rostest
    rostest.rosrun('hbvs', 'test_keyframes', TestKeyframes)
