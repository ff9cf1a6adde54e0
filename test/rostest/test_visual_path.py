#!/usr/bin/python3
"""rostest: following a recorded path reaches every key-frame in order, ends within 0.15 m of the
recorded end with a lateral deviation of at most 0.2 m, under 60 % illumination and an occluder,
and the servo reports the key-frame index in its status."""
import math
import os
import sys
import tempfile
import unittest

import rospy
import rostest
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_visual_path import VisualPath, extract_keyframes  # noqa: E402

SPEED = 0.3
PATH = [(4.0, 0.0), (0.5 * math.pi, 1.0), (3.0, 0.0)]  # the corridor's turn, from x = 5
ORIGIN = (5.0, 0.0, 0.0)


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
        with open(log, 'w') as f:  # kept for a failure's post-mortem
            f.write('stamp,keyframe,state,cost,angular_z,x,y,message\n')
            for r in vp.status_log:
                f.write('%.3f,%d,%d,%.6g,%.5f,%.4f,%.4f,"%s"\n' % r)
        print(res, log)
        self.assertEqual(res['keyframes'], n)
        self.assertEqual(res['keyframes_reached'], n)
        self.assertTrue(res['in_order'], vp.kf_seq)
        self.assertEqual(vp.kf_seq, list(range(n)))  # every key-frame, one after the other
        self.assertLess(res['final_position_error_m'], 0.15)
        self.assertLess(res['max_lateral_deviation_m'], 0.2)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_visual_path', TestVisualPath)
