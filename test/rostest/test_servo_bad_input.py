#!/usr/bin/python3
"""rostest: every kind of bad input leaves hbvs_servo alive, in FAULT, commanding zero twist,
with a message naming what to fix; good input brings it back."""
import math
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Twist
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import SetBool

from hbvs.msg import ServoStatus
from hbvs.srv import SetImage

W, H = 160, 120


def texture(shift=0):
    """A smooth random colour texture, shifted right by `shift` pixels."""
    rng = np.random.RandomState(7)
    small = rng.randint(0, 255, (H // 8 + 2, W // 8 + 2, 3)).astype(np.float64)
    big = np.kron(small, np.ones((8, 8, 1)))
    k = np.exp(-0.5 * (np.arange(-6, 7) / 3.0) ** 2)
    k /= k.sum()
    for ax in (0, 1):
        big = np.apply_along_axis(lambda r: np.convolve(r, k, mode='same'), ax, big)
    return np.ascontiguousarray(big[4:4 + H, 4 + shift:4 + shift + W]).astype(np.uint8)


def image_msg(a, encoding='bgr8'):
    m = Image()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = 'camera_optical'
    m.height, m.width = a.shape[0], a.shape[1]
    m.encoding = encoding
    m.step = a.strides[0]
    m.data = a.tobytes()
    return m


def info_msg(K=None, w=W, h=H, D=None):
    c = CameraInfo()
    c.header.frame_id = 'camera_optical'
    c.width, c.height = w, h
    f = 0.5 * W / math.tan(math.radians(30))
    c.K = K if K is not None else [f, 0, (W - 1) / 2.0, 0, f, (H - 1) / 2.0, 0, 0, 1]
    c.D = D if D is not None else [0.0] * 5
    c.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    c.P = [c.K[0], 0, c.K[2], 0, 0, c.K[4], c.K[5], 0, 0, 0, 1, 0]
    return c


class Node:
    """One servo instance under test."""

    def __init__(self, ns, depth=False):
        self.status, self.cmds = None, []
        self.img = rospy.Publisher(ns + '/image_raw', Image, queue_size=1)
        self.info = rospy.Publisher(ns + '/camera_info', CameraInfo, queue_size=1, latch=True)
        self.depth = rospy.Publisher(ns + '/depth/image_raw', Image, queue_size=2) if depth else None
        self.depth_info = rospy.Publisher(ns + '/depth/camera_info', CameraInfo, queue_size=1,
                                          latch=True) if depth else None
        rospy.Subscriber(ns + '/hbvs_servo/status', ServoStatus, self.on_status)
        rospy.Subscriber(ns + '/cmd_vel', Twist, lambda m: self.cmds.append(m))
        rospy.wait_for_service(ns + '/hbvs_servo/set_desired_image', 30)
        self.set_desired = rospy.ServiceProxy(ns + '/hbvs_servo/set_desired_image', SetImage)
        self.start = rospy.ServiceProxy(ns + '/hbvs_servo/start', SetBool)
        t0 = time.time()
        while self.img.get_num_connections() == 0 or self.info.get_num_connections() == 0 or (
                depth and (self.depth.get_num_connections() == 0 or self.depth_info.get_num_connections() == 0)):
            assert time.time() - t0 < 30, 'servo did not subscribe'
            time.sleep(0.05)

    def on_status(self, m):
        self.status = m

    def send(self, msg, n=3, depth=None, depth_age=0.0):
        """Publishes an image n times (each after `depth`, stamped `depth_age` [s] before it, when given);
        returns the last status seen for it."""
        for _ in range(n):
            self.status = None
            self.cmds = []
            msg.header.stamp = rospy.Time.now()
            if depth is not None:
                depth.header.stamp = msg.header.stamp - rospy.Duration(depth_age)
                self.depth.publish(depth)
                time.sleep(0.05)
            self.img.publish(msg)
            t0 = time.time()
            while (self.status is None or not self.cmds) and time.time() - t0 < 10:
                time.sleep(0.005)
        assert self.status is not None, 'no status: is the node alive?'
        return self.status, self.cmds[-1]


def depth_msg(z, encoding='32FC1', frame='camera_optical'):
    """A depth image: z [m] as 32FC1, or as 16UC1 [mm]."""
    a = np.ascontiguousarray(z.astype(np.float32) if encoding == '32FC1' else np.round(z * 1000).astype(np.uint16))
    m = image_msg(a, encoding)
    m.header.frame_id = frame
    return m


def is_zero(t):
    return all(v == 0.0 for v in (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z))


class TestBadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('test_servo_bad_input')
        cls.gray = Node('/gray')   # feature intensity
        cls.col = Node('/colour')  # feature hs
        cls.rgbd = Node('/rgbd', depth=True)  # feature intensity, interaction_depth current
        cls.good = image_msg(texture(0))
        cls.shifted = image_msg(texture(3))

    def expect_fault(self, node, msg, words, **depth):
        s, cmd = node.send(msg, **depth)
        self.assertEqual(s.state, ServoStatus.FAULT, 'state %s (%s), expected FAULT' % (s.state_name, s.message))
        for w in words:
            self.assertIn(w, s.message)
        self.assertTrue(is_zero(cmd), 'non-zero twist in FAULT: %s' % cmd)

    def expect_servoing(self, node, **depth):
        s, cmd = node.send(self.shifted, **depth)
        self.assertEqual(s.state, ServoStatus.SERVOING, '%s: %s' % (s.state_name, s.message))
        self.assertFalse(is_zero(cmd), 'servoing on a shifted image must command motion')
        self.assertTrue(all(math.isfinite(v) for v in (cmd.linear.x, cmd.angular.y)))
        return s

    def test_1_missing_camera_info(self):
        self.expect_fault(self.gray, self.good, ['no camera_info'])

    def test_2_uncalibrated_and_nan_camera_info(self):
        self.gray.info.publish(info_msg(K=[0.0] * 9))
        time.sleep(0.3)
        self.expect_fault(self.gray, self.good, ['uncalibrated'])
        k = list(info_msg().K)
        k[2] = float('nan')
        self.gray.info.publish(info_msg(K=k))
        time.sleep(0.3)
        self.expect_fault(self.gray, self.good, ['NaN'])

    def test_3_good_input_servoes(self):
        for n in (self.gray, self.col):
            n.info.publish(info_msg())
            time.sleep(0.3)
            r = n.set_desired(image=self.good)
            self.assertTrue(r.success, r.message)
            self.assertTrue(n.start(True).success)
            self.expect_servoing(n)

    def test_4_bad_images_then_recovery(self):
        n = self.gray
        cases = [
            (image_msg(np.zeros((H, W), np.float32), '32FC1'), ['encoding', '32FC1']),
            (image_msg(texture(0)[:80, :100].copy()), ['100x80', '160x120']),
            (Image(encoding='bgr8'), ['empty']),
            (Image(width=W, height=H, encoding='bgr8', step=W * 3, data=bytes(10)), ['malformed']),
        ]
        for msg, words in cases:
            self.expect_fault(n, msg, words)
            self.expect_servoing(n)  # recovers as soon as good images return

    def test_5_gray_stream_for_a_colour_feature(self):
        n = self.col
        gray = image_msg(np.ascontiguousarray(texture(0)[:, :, 1]), 'mono8')
        self.expect_fault(n, gray, ['colour'])
        r = n.set_desired(image=gray)
        self.assertFalse(r.success)
        self.assertIn('colour', r.message)
        self.expect_servoing(n)

    def test_6_other_encodings_are_accepted(self):
        n = self.gray
        a = texture(3)
        for enc, img in (('rgb8', a[:, :, ::-1]), ('bgra8', np.dstack([a, np.full((H, W), 255, np.uint8)])),
                         ('rgba8', np.dstack([a[:, :, ::-1], np.full((H, W), 255, np.uint8)])),
                         ('mono16', (a[:, :, 1].astype(np.uint16) * 256)), ('mono8', a[:, :, 1])):
            s, cmd = n.send(image_msg(np.ascontiguousarray(img), enc), n=1)
            self.assertEqual(s.state, ServoStatus.SERVOING, '%s: %s' % (enc, s.message))
        # big-endian mono16: the same image as little-endian gives the same cost
        word = a[:, :, 1].astype(np.uint16) * 256 + 77
        little, _ = n.send(image_msg(np.ascontiguousarray(word.astype('<u2')), 'mono16'), n=1)
        big_msg = image_msg(np.ascontiguousarray(word.astype('>u2')), 'mono16')
        big_msg.is_bigendian = 1
        big, _ = n.send(big_msg, n=1)
        self.assertEqual(big.state, ServoStatus.SERVOING, big.message)
        self.assertAlmostEqual(big.cost, little.cost, places=9)
        # ... a tie of the 8-bit rounding too (x.5 of a gray level)
        tie = a[:, :, 1].astype(np.uint16) * 256 + 128
        little_tie, _ = n.send(image_msg(np.ascontiguousarray(tie.astype('<u2')), 'mono16'), n=1)
        big_tie_msg = image_msg(np.ascontiguousarray(tie.astype('>u2')), 'mono16')
        big_tie_msg.is_bigendian = 1
        big_tie, _ = n.send(big_tie_msg, n=1)
        self.assertAlmostEqual(big_tie.cost, little_tie.cost, places=9)
        # the 16 bits are kept: 77 and 177 of 256 (the same 8-bit level) give different costs
        self.assertNotAlmostEqual(little.cost, little_tie.cost, places=9)

    def test_7_watchdog_zero_twist_without_images(self):
        n = self.gray
        n.send(self.shifted, n=1)
        n.cmds = []
        t0 = time.time()
        # the zero twist and the status come on two topics: either may arrive first
        while time.time() - t0 < 3.0 and not (n.status and n.status.state == ServoStatus.FAULT and n.cmds
                                               and is_zero(n.cmds[-1])):
            time.sleep(0.05)
        self.assertEqual(n.status.state, ServoStatus.FAULT)
        self.assertIn('no image', n.status.message)
        self.assertTrue(n.cmds and is_zero(n.cmds[-1]))
        self.expect_servoing(n)

    def test_8_distortion_roi_binning_and_a_camera_change(self):
        n = self.gray
        d = [0.1, float('nan'), 0, 0, 0]
        n.info.publish(info_msg(D=d))
        time.sleep(0.3)
        self.expect_fault(n, self.good, ['D (distortion)', 'NaN'])
        # binning 2: the images are 80x60 with the intrinsics halved; the desired image (160x120)
        # no longer fits, and the fault says so (not 'no desired image')
        c = info_msg()
        c.binning_x = c.binning_y = 2
        n.info.publish(c)
        time.sleep(0.3)
        small = image_msg(np.ascontiguousarray(texture(0)[::2, ::2]))
        self.expect_fault(n, small, ['desired image is 160x120', 'camera_info now says 80x60'])
        # a region of interest: likewise cropped
        c = info_msg()
        c.roi.x_offset, c.roi.y_offset, c.roi.width, c.roi.height = 40, 30, 80, 60
        n.info.publish(c)
        time.sleep(0.3)
        self.expect_fault(n, small, ['camera_info now says 80x60'])
        c.roi.x_offset = 100  # beyond the sensor
        n.info.publish(c)
        time.sleep(0.3)
        self.expect_fault(n, small, ['roi', 'outside'])
        n.info.publish(info_msg())
        time.sleep(0.3)
        self.expect_servoing(n)

    def test_9_nan_from_dynamic_reconfigure_is_refused(self):
        import dynamic_reconfigure.client
        n = self.gray
        client = dynamic_reconfigure.client.Client('/gray/hbvs_servo', timeout=10)
        before = client.get_configuration(timeout=10)
        after = client.update_configuration({'gain': float('nan'), 'mu': 0.2})
        self.assertEqual(after['gain'], before['gain'])  # the node kept its values ...
        self.assertEqual(after['mu'], before['mu'])      # ... all of them (one update is one change)
        self.expect_servoing(n)
        after = client.update_configuration({'gain': 2.0})
        self.assertEqual(after['gain'], 2.0)
        self.expect_servoing(n)

    def test_10_depth_input(self):
        """interaction_depth current: every kind of bad depth is a fault naming what to fix, with zero
        twist; good depth servoes, the readings missing counted in ~status."""
        n = self.rgbd
        n.info.publish(info_msg())
        time.sleep(0.3)
        relief = np.tile(np.linspace(0.8, 1.6, W), (H, 1))  # a wall turned away: 0.8 to 1.6 m
        good = depth_msg(relief)
        self.expect_fault(n, self.good, ['no depth image received', 'depth/image_raw'])
        self.expect_fault(n, self.good, ['no depth camera_info'], depth=good)
        n.depth_info.publish(info_msg(w=2 * W, h=2 * H))
        time.sleep(0.3)
        self.expect_fault(n, self.good, ['depth camera_info', 'not the colour camera'], depth=good)
        n.depth_info.publish(info_msg())
        time.sleep(0.3)
        # the desired image: without its depth refused, with it taken
        r = n.set_desired(image=self.good)
        self.assertFalse(r.success)
        self.assertIn("needs the desired image's depth", r.message)
        r = n.set_desired(image=self.good, depth=good)
        self.assertTrue(r.success, r.message)
        self.assertTrue(n.start(True).success)
        self.expect_servoing(n, depth=good)
        holes = relief.copy()
        holes[:, :W // 4] = np.nan    # a quarter without a reading (REP 118: NaN ...
        holes[:H // 2, W // 4:W // 2] = 0.0  # ... or 0): an eighth more
        s = self.expect_servoing(n, depth=depth_msg(holes))
        self.assertAlmostEqual(s.depth_missing, 0.375, places=3)
        s = self.expect_servoing(n, depth=depth_msg(relief, '16UC1'))  # [mm]
        self.assertEqual(s.depth_missing, 0.0)
        cases = [
            (dict(depth=depth_msg(relief.astype(np.uint8), 'mono8')), ['depth image encoding', '16UC1']),
            (dict(depth=depth_msg(relief[:60, :80])), ['depth image is 80x60', '160x120']),
            (dict(depth=depth_msg(relief, frame='other_frame')), ["frame 'other_frame'", 'registered']),
            (dict(depth=depth_msg(np.full((H, W), np.nan))), ['no reading']),
            (dict(depth=good, depth_age=0.5), ['no depth image within 0.1 s', 'stopped']),  # a stream that stopped
        ]
        for depth, words in cases:
            self.expect_fault(n, self.good, words, **depth)
            self.expect_servoing(n, depth=good)  # recovers as soon as good depth returns
        # the desired depth of another size is refused
        r = n.set_desired(image=self.good, depth=depth_msg(relief[:60, :80]))
        self.assertFalse(r.success)
        self.assertIn('80x60', r.message)


if __name__ == '__main__':
    rostest.rosrun('hbvs', 'test_servo_bad_input', TestBadInput)
