#!/usr/bin/python3
"""rostest: a missing, empty or corrupt key-frame set, one without stamps, or one of another size
than the camera's images leaves hbvs_servo up, in FAULT, commanding zero twist, with a message
naming the problem."""
import math
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from sensor_msgs.msg import CameraInfo, Image

from hbvs.msg import ServoStatus


class TestBadKeyframes(unittest.TestCase):
    def test_faults(self):
        rospy.init_node('test_servo_keyframes_bad')
        # namespace: words in the message
        cases = {'/missing': 'cannot read', '/empty': 'empty', '/corrupt': 'cannot read key-frame image',
                 '/nostamp': "has no numeric 'stamp'", '/wrongsize': 'key-frame 0 is 80x60 but the camera'}
        status, cmds, pubs = {}, {}, {}
        for ns in cases:
            rospy.Subscriber(ns + '/hbvs_servo/status', ServoStatus, lambda m, ns=ns: status.__setitem__(ns, m))
            rospy.Subscriber(ns + '/cmd_vel', Twist, lambda m, ns=ns: cmds.__setitem__(ns, m))
            pubs[ns] = (rospy.Publisher(ns + '/image_raw', Image, queue_size=1),
                        rospy.Publisher(ns + '/camera_info', CameraInfo, queue_size=1, latch=True))
        time.sleep(2.0)
        f = 80.0 / math.tan(math.radians(30))
        info = CameraInfo(width=160, height=120, K=[f, 0, 79.5, 0, f, 59.5, 0, 0, 1])
        img = Image(width=160, height=120, encoding='mono8', step=160, data=bytes(range(160)) * 120)
        t0 = time.time()
        def settled():  # every node has said what is wrong (the watchdog may speak first)
            return all(ns in status and cases[ns] in status[ns].message for ns in cases)
        while time.time() - t0 < 20 and not settled():
            for ns, (pi, pc) in pubs.items():
                pc.publish(info)
                pi.publish(img)
            time.sleep(0.1)
        for ns, words in cases.items():
            self.assertIn(ns, status, 'no status from %s: node down?' % ns)
            s = status[ns]
            self.assertEqual(s.state, ServoStatus.FAULT, '%s: %s' % (ns, s.state_name))
            self.assertIn('key-frame set unusable', s.message)
            self.assertIn(words, s.message)
            c = cmds[ns]
            self.assertEqual((c.linear.x, c.angular.z), (0.0, 0.0))


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_keyframes_bad', TestBadKeyframes)
