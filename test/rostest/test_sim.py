#!/usr/bin/python3
"""rostest of hbvs_sim in lockstep: calibrated camera_info, tf, exact frame period, and a
commanded camera twist moves the camera exactly as the SE(3) exponential predicts."""
import math
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist
from sensor_msgs.msg import CameraInfo, Image


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def se3_exp(v, w, dt):
    v, w = np.asarray(v) * dt, np.asarray(w) * dt
    th = np.linalg.norm(w)
    W = skew(w)
    A, B, C = math.sin(th) / th, (1 - math.cos(th)) / th ** 2, (th - math.sin(th)) / th ** 3
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + A * W + B * W @ W
    T[:3, 3] = (np.eye(3) + B * W + C * W @ W) @ v
    return T


def quat_to_R(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose_to_T(p):
    T = np.eye(4)
    T[:3, :3] = quat_to_R(p.orientation)
    T[:3, 3] = [p.position.x, p.position.y, p.position.z]
    return T


class TestSim(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('test_sim')
        cls.lock = threading.Lock()
        cls.images, cls.infos, cls.poses = [], [], {}
        cls.reply = None
        cls.cmd = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        rospy.Subscriber('camera_info', CameraInfo, lambda m: cls.infos.append(m))
        rospy.Subscriber('/hbvs_sim/camera_pose', PoseStamped, cls.on_pose)
        rospy.Subscriber('image_raw', Image, cls.on_image, queue_size=10)
        cls.depths = []
        rospy.Subscriber('depth/image_raw', Image, lambda m: cls.depths.append(m), queue_size=10)
        cls.tf = tf2_ros.Buffer()
        cls.tfl = tf2_ros.TransformListener(cls.tf)

    @classmethod
    def on_pose(cls, m):
        with cls.lock:
            cls.poses[m.header.stamp.to_nsec()] = pose_to_T(m.pose)

    @classmethod
    def on_image(cls, m):
        with cls.lock:
            cls.images.append(m)
            r = cls.reply
        if r is not None:
            cls.cmd.publish(r)

    def wait_images(self, n, timeout=30.0):
        t0 = time.time()
        while len(self.images) < n:
            self.assertLess(time.time() - t0, timeout, 'too few images from hbvs_sim')
            time.sleep(0.01)

    def test_1_camera_info_image_and_tf(self):
        self.wait_images(3)
        self.assertTrue(self.infos, 'no camera_info')
        info, img = self.infos[-1], self.images[-1]
        self.assertEqual((info.width, info.height), (160, 120))
        self.assertEqual((img.width, img.height, img.encoding), (160, 120, 'bgr8'))
        self.assertGreater(info.K[0], 0.0)  # calibrated
        self.assertAlmostEqual(info.K[0], 80.0 / math.tan(math.radians(30.0)), places=6)
        self.assertEqual(img.header.frame_id, 'camera_optical')
        t = self.tf.lookup_transform('world', 'camera_optical', rospy.Time(0), rospy.Duration(5.0))
        self.assertAlmostEqual(t.transform.translation.z, -0.8, places=6)
        self.assertGreater(np.frombuffer(img.data, np.uint8).std(), 5.0)  # textured, not blank

    def test_1b_registered_depth_image(self):
        """depth/image_raw: the same frame's depth, 32FC1 in metres (REP 118), registered to image_raw."""
        self.wait_images(3)
        t0 = time.time()
        while not self.depths:
            self.assertLess(time.time() - t0, 10.0, 'no depth image from hbvs_sim')
            time.sleep(0.01)
        d = self.depths[-1]
        self.assertEqual((d.width, d.height, d.encoding), (160, 120, '32FC1'))
        self.assertEqual(d.header.frame_id, 'camera_optical')
        z = np.frombuffer(d.data, np.float32).reshape(d.height, d.width)
        # the gantry scene's wall, fronto-parallel 0.8 m ahead at the reference pose
        self.assertAlmostEqual(float(z[60, 80]), 0.8, delta=0.05)
        self.assertTrue(np.all(np.isfinite(z[40:80, 60:100])))

    def test_2_frame_period(self):
        n0 = len(self.images)
        w0 = time.time()
        self.wait_images(n0 + 12)
        wall = time.time() - w0
        stamps = [m.header.stamp.to_sec() for m in self.images[n0:n0 + 12]]
        d = np.diff(stamps)
        if rospy.get_param('/use_sim_time', False):
            self.assertTrue(np.allclose(d, 1.0 / 20.0, atol=1e-6), 'lockstep frame periods %s' % d)
        else:
            # real time: 20 Hz within 20 %
            self.assertAlmostEqual(np.mean(d), 0.05, delta=0.01)
            self.assertAlmostEqual(wall / 12.0, 0.05, delta=0.015)

    def test_3_twist_moves_camera_as_predicted(self):
        if not rospy.get_param('/use_sim_time', False):
            return self.check_realtime_twist()
        v, w = [0.02, -0.01, 0.03], [0.05, -0.1, 0.2]
        tw = Twist()
        tw.linear.x, tw.linear.y, tw.linear.z = v
        tw.angular.x, tw.angular.y, tw.angular.z = w
        with self.lock:
            n0 = len(self.images)
            type(self).reply = tw
        self.wait_images(n0 + 25)
        with self.lock:
            type(self).reply = None
            frames = [m.header.stamp.to_nsec() for m in self.images[n0:n0 + 25]]
        # frame n0 got the first reply: poses of frames n0 and n0 + 20 differ by exp(xi 20 dt)
        T0, T1 = self.poses[frames[0]], self.poses[frames[20]]
        expected = T0 @ se3_exp(v, w, 20 / 20.0)
        self.assertLess(np.abs(T1 - expected).max(), 1e-6, 'moved to\n%s\nexpected\n%s' % (T1, expected))

    def check_realtime_twist(self):
        """Real time: a twist streamed for 1 s moves the camera ~vx * 1 s; after the stream
        stops, cmd_timeout makes the camera stop."""
        tw = Twist()
        tw.linear.x = 0.1
        with self.lock:
            p0 = self.poses[max(self.poses)]
        t0 = time.time()
        while time.time() - t0 < 1.0:
            self.cmd.publish(tw)
            time.sleep(0.02)
        time.sleep(0.6)  # > cmd_timeout (0.3 s): stopped
        with self.lock:
            p1 = self.poses[max(self.poses)]
        time.sleep(0.4)
        with self.lock:
            p2 = self.poses[max(self.poses)]
        moved = np.linalg.inv(p0) @ p1
        # The last command is applied until it is cmd_timeout (0.3 s) old: the camera moves for
        # between 1.0 and 1.3 s (+- one 0.05 s frame) at 0.1 m/s, along its x axis.
        self.assertGreaterEqual(moved[0, 3], 0.1 * (1.0 - 0.05))
        self.assertLessEqual(moved[0, 3], 0.1 * (1.3 + 0.05))
        self.assertLess(abs(moved[1, 3]) + abs(moved[2, 3]), 1e-6)
        self.assertLess(np.abs(p2 - p1).max(), 1e-9, 'camera still moving after the command stopped')


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_sim', TestSim)
