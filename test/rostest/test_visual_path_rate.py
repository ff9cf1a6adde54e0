#!/usr/bin/python3
"""rostest: a path recorded at 30 or 60 Hz (2 m, the corridor's left turn, 1.5 m at 0.3 m/s) and
replayed open loop into hbvs_servo in path mode, once in real time and once with two frames in three
dropped: the key-frame index walks through the whole set one at a time and stays within two
key-frames of the recording's own (the pacing follows the stamps, not a frame count), and the yaw
rate commanded in the turn is the recorded one (0.3 rad/s) within 30 %."""
import bisect
import os
import subprocess
import sys
import tempfile
import time
import unittest

import rosbag
import rospy
import rostest
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from hbvs_visual_path import VisualPath, extract_keyframes  # noqa: E402
from hbvs.msg import ServoStatus  # noqa: E402
from hbvs.srv import SavePath  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

SPEED = 0.3
ORIGIN = (7.0, 0.0, 0.0)
PATH = [(2.0, 0.0), (1.5707963267948966, 1.0), (1.5, 0.0)]


class TestVisualPathRate(unittest.TestCase):
    def test_replay_at_camera_rate(self):
        rospy.init_node('test_visual_path_rate')
        rate = float(rospy.get_param('~rate'))
        d = tempfile.mkdtemp()
        bag = os.path.join(d, 'path.bag')
        rec = VisualPath().record(bag, speed=SPEED, rate=rate, path=PATH, origin=ORIGIN)
        self.assertGreater(rec['frames'], 16 * rate)
        extract_keyframes(bag, os.path.join(d, 'kf'))
        index = yaml.safe_load(open(os.path.join(d, 'kf', 'keyframes.yaml')))['keyframes']
        stamps = [k['stamp'] for k in index]
        n = len(stamps)
        thinned = os.path.join(d, 'thinned.bag')  # every third frame: a camera dropping frames under load
        with rosbag.Bag(bag) as src, rosbag.Bag(thinned, 'w') as dst:
            count = {}
            for topic, msg, t in src.read_messages(topics=['/image_raw', '/camera_info']):
                count[topic] = count.get(topic, 0) + 1
                if (count[topic] - 1) % 3 == 0:
                    dst.write(topic, msg, t)

        statuses = []
        rospy.Subscriber('/replay/hbvs_servo/status', ServoStatus, statuses.append, queue_size=5000)
        rospy.wait_for_service('/replay/hbvs_servo/load_keyframes', 30)
        load = rospy.ServiceProxy('/replay/hbvs_servo/load_keyframes', SavePath)
        start = rospy.ServiceProxy('/replay/hbvs_servo/start', SetBool)
        for name, path in (('every frame', bag), ('one frame in three', thinned)):
            r = load(path=os.path.join(d, 'kf', 'keyframes.yaml'))
            self.assertTrue(r.success, r.message)
            start(True)
            del statuses[:]
            play = subprocess.run(['rosbag', 'play', '--delay', '1', path, '--topics', '/image_raw', '/camera_info',
                                   '/image_raw:=/replay/image_raw', '/camera_info:=/replay/camera_info'],
                                  capture_output=True, text=True, timeout=180)
            self.assertEqual(play.returncode, 0, play.stderr)
            time.sleep(0.5)
            servoing = [s for s in statuses if s.state == ServoStatus.SERVOING]
            kf = [s.keyframe_index for s in servoing]
            # the recording's own key-frame at each image's stamp
            lag = [s.keyframe_index - (bisect.bisect_right(stamps, s.header.stamp.to_sec()) - 1) for s in servoing]
            turn = [s.command.angular.z for s in servoing if 2.3 < SPEED * (s.header.stamp.to_sec() - stamps[0]) < 3.3]
            mean_turn = sum(turn) / len(turn) if turn else float('nan')
            # printed before the checks, so that a failing run says what it saw
            print('[%g Hz, %s] %d servoing frames of %d statuses (states %s), key-frames %d..%d of %d, index - '
                  'recorded index in [%d, %d], stamps %.2f..%.2f s, mean yaw rate in the turn %.3f rad/s '
                  '(recorded 0.300)' % (
                      rate, name, len(servoing), len(statuses), sorted(set(s.state for s in statuses)),
                      min(kf) if kf else -1, max(kf) if kf else -1, n, min(lag) if lag else 0, max(lag) if lag else 0,
                      servoing[0].header.stamp.to_sec() - stamps[0] if servoing else 0,
                      servoing[-1].header.stamp.to_sec() - stamps[0] if servoing else 0, mean_turn))
            sys.stdout.flush()
            self.assertGreater(len(servoing), 0.25 * rec['frames'], name)
            self.assertTrue(all(b - a in (0, 1) for a, b in zip(kf, kf[1:])), (name, kf))
            self.assertGreaterEqual(max(kf), n - 2, name)
            self.assertLessEqual(max(abs(x) for x in lag), 2, (name, lag))
            self.assertGreater(mean_turn, 0.21, name)
            self.assertLess(mean_turn, 0.39, name)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_visual_path_rate', TestVisualPathRate)
