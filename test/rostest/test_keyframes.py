#!/usr/bin/python3
"""The key-frame tool samples a bag at the requested rate: count and stamps checked; a missing
topic or bag is an error."""
import importlib.util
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
        # --last: the same six, and the bag's last image (t = 10 + 119/30 s, 0.63 s after the sixth) as a
        # seventh
        r = subprocess.run([sys.executable, TOOL, bag, out + 'L', '--rate', '1.5', '--last'], capture_output=True,
                           text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        kl = yaml.safe_load(open(os.path.join(out + 'L', 'keyframes.yaml')))['keyframes']
        self.assertEqual(len(kl), 7)
        np.testing.assert_allclose([k['stamp'] for k in kl[:6]], stamps, atol=1e-9)
        self.assertAlmostEqual(kl[6]['stamp'], 10.0 + 119 / 30.0, places=6)
        self.assertTrue(os.path.exists(os.path.join(out + 'L', kl[6]['file'])))
        # ... but when the last image comes less than half a period after the last sampled key-frame,
        # it replaces that one: 122 frames at 30 fps have key-frames at 0, 0.667, ..., 3.333, 4.0 s and end at 4.033 s
        make_bag(os.path.join(d, 'p2.bag'), seconds=4.1)
        r = subprocess.run([sys.executable, TOOL, os.path.join(d, 'p2.bag'), out + 'R', '--rate', '1.5', '--last'],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        kr = yaml.safe_load(open(os.path.join(out + 'R', 'keyframes.yaml')))['keyframes']
        self.assertEqual(len(kr), 7)
        self.assertAlmostEqual(kr[5]['stamp'], 10.0 + 100 / 30.0, places=6)
        self.assertAlmostEqual(kr[6]["stamp"], 10.0 + 121 / 30.0, places=6)
        self.assertEqual(sorted(f for f in os.listdir(out + 'R') if f.endswith('.png')), [k['file'] for k in kr])

    def test_change(self):
        """--change: a key-frame where the view's match with the previous one fell below C; a view that moves
        4x faster gets about 4x more key-frames, the rate alone (0.1 Hz here) none but the first."""
        d = tempfile.mkdtemp()
        bag = os.path.join(d, 'slide.bag')
        rng = np.random.RandomState(1)
        texture = (rng.rand(48, 4000) * 255).astype(np.uint8)
        texture = np.repeat(np.repeat(texture[:, ::4], 4, axis=1), 1, axis=0)  # 4-px blobs across
        x = 0
        with rosbag.Bag(bag, 'w') as b:
            for k in range(120):
                x += 1 if k < 60 else 4  # slow for 2 s, then 4x faster
                t = rospy.Time.from_sec(10.0 + k / 30.0)
                m = Image(height=48, width=128, encoding='mono8', step=128,
                          data=texture[:, x:x + 128].tobytes())
                m.header.stamp = t
                b.write('/image_raw', m, t)
        out = os.path.join(d, 'kf')
        r = subprocess.run([sys.executable, TOOL, bag, out, '--rate', '0.1', '--change', '0.8', '--min-gap', '0'],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        idx = yaml.safe_load(open(os.path.join(out, 'keyframes.yaml')))
        self.assertEqual(idx['change'], 0.8)
        stamps = np.array([k['stamp'] for k in idx['keyframes']])
        slow, fast = np.sum(stamps < 12.0), np.sum(stamps >= 12.0)
        self.assertGreaterEqual(slow, 2, stamps)
        self.assertGreaterEqual(fast, 3 * slow - 2, stamps)
        # no sooner than --min-gap after the previous key-frame (0.3 s: the follower's keyframe_min_time)
        r = subprocess.run([sys.executable, TOOL, bag, out + 'g', '--rate', '0.1', '--change', '0.8'],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        gapped = np.array([k['stamp'] for k in yaml.safe_load(open(os.path.join(out + 'g', 'keyframes.yaml')))['keyframes']])
        self.assertTrue(np.all(np.diff(gapped) >= 0.3 - 1e-6), gapped)
        self.assertLess(len(gapped), len(stamps))
        r = subprocess.run([sys.executable, TOOL, bag, out + '0', '--rate', '0.1'], capture_output=True, text=True)
        self.assertEqual(len(yaml.safe_load(open(os.path.join(out + '0', 'keyframes.yaml')))['keyframes']), 1)
        # the measure is hbvs::PathLocaliser's: the confidences of gtest KeyframeSelector.TakesAViewThatNoLongerMatches
        spec = importlib.util.spec_from_file_location('hbvs_keyframes', TOOL)
        kf = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(kf)
        u, v = np.arange(400)[None, :].astype(float), np.arange(48)[:, None].astype(float)
        tex = np.floor(127.5 + 60 * np.sin(0.37 * u) + 40 * np.cos(0.23 * v + 0.011 * u * u / 10)).astype(np.uint8)
        for dx, c in ((1, 0.949890), (3, 0.950077), (21, 0.601514)):
            self.assertAlmostEqual(kf.place_confidence(kf.reduced(tex[:, dx:dx + 128]), kf.reduced(tex[:, :128])), c,
                                   places=4)
        r = subprocess.run([sys.executable, TOOL, bag, out + 'x', '--change', '1.5'], capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn('change must be in (0, 1)', r.stderr)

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
