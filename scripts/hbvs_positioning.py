#!/usr/bin/python3
"""Positioning run against hbvs_sim + hbvs_servo: take the desired image at the reference pose,
move the camera to the start pose, servo until converged or a time limit, record everything.

Used by launch/positioning_demo.launch (as a node) and imported by the closed-loop rostests."""
import math
import os
import sys
import time

import numpy as np
import rospy
from geometry_msgs.msg import Pose
from sensor_msgs.msg import Image
from std_srvs.srv import SetBool

from hbvs.msg import ServoStatus, SimPoseError
from hbvs.srv import SavePath, SetImage, SetPose

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hbvs_keyframes import image_array  # noqa: E402  (the scripts' one image decoder)


def pose_from_list(v):
    """[x, y, z, rx_deg, ry_deg, rz_deg] (R = Rx Ry Rz) -> geometry_msgs/Pose."""
    rx, ry, rz = [math.radians(a) for a in v[3:6]]
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    R = Rx @ Ry @ Rz
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    if w > 1e-6:
        q = [(R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w]
    else:  # 180 deg rotations
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k]) * 2
        q = [0.0, 0.0, 0.0, (R[k, j] - R[j, k]) / s]
        q[i] = s / 4
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
    p = Pose()
    p.position.x, p.position.y, p.position.z = v[0], v[1], v[2]
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
    return p


def gray(a):
    a = a.astype(np.float64)
    return a if a.ndim == 2 else 0.114 * a[:, :, 0] + 0.587 * a[:, :, 1] + 0.299 * a[:, :, 2]


class PositioningRun:
    def __init__(self, sim='/hbvs_sim', servo='/hbvs_servo', image_topic='image_raw', depth_topic=None):
        self.sim_ns, self.servo_ns = sim, servo
        self.last_image, self.frames = None, 0
        self.last_depth, self.desired_depth = None, None  # the camera's depth (depth_topic), the desired image's
        self.status, self.error = None, None
        self.log = []  # (iteration, cost, twist[6], translation_error, rotation_error, computation_time)
        self.recording = False
        rospy.Subscriber(image_topic, Image, self._on_image, queue_size=1)
        if depth_topic:
            rospy.Subscriber(depth_topic, Image, self._on_depth, queue_size=1)
        rospy.Subscriber(servo + '/status', ServoStatus, self._on_status, queue_size=50)
        rospy.Subscriber(sim + '/pose_error', SimPoseError, self._on_error, queue_size=50)
        for s in (sim + '/set_pose', servo + '/set_desired_image', servo + '/start', servo + '/save_desired_image'):
            rospy.wait_for_service(s, timeout=60.0)
        self.set_pose = rospy.ServiceProxy(sim + '/set_pose', SetPose)
        self.set_desired = rospy.ServiceProxy(servo + '/set_desired_image', SetImage)
        self.start_srv = rospy.ServiceProxy(servo + '/start', SetBool)
        self.save_desired = rospy.ServiceProxy(servo + '/save_desired_image', SavePath)
        self.load_desired = rospy.ServiceProxy(servo + '/load_desired_image', SavePath)

    def _on_image(self, msg):
        self.last_image = msg
        self.frames += 1

    def _on_depth(self, msg):
        self.last_depth = msg

    def _on_error(self, msg):
        self.error = msg

    def _on_status(self, msg):
        self.status = msg
        if self.recording and msg.state in (ServoStatus.SERVOING, ServoStatus.CONVERGED):
            v = msg.command  # what the robot is sent: the law's twist after the command limits
            e = self.error
            self.log.append((msg.iteration, msg.cost, [v.linear.x, v.linear.y, v.linear.z, v.angular.x,
                                                       v.angular.y, v.angular.z],
                             e.translation if e else float('nan'), e.rotation if e else float('nan'),
                             msg.computation_time))

    def wait_frames(self, n, wall_timeout=30.0):
        """Waits until n more frames arrived (frames in flight then show the new state)."""
        target, t0 = self.frames + n, time.time()
        while self.frames < target and not rospy.is_shutdown():
            if time.time() - t0 > wall_timeout:
                raise RuntimeError('no images from the simulator for %.0f s' % wall_timeout)
            time.sleep(0.002)

    def wait_status(self, pred, wall_timeout=30.0):
        t0 = time.time()
        while not rospy.is_shutdown():
            if self.status is not None and pred(self.status):
                return self.status
            if time.time() - t0 > wall_timeout:
                raise RuntimeError('servo status never satisfied the condition (last: %s)' % self.status)
            time.sleep(0.002)

    def move(self, pose_list, set_reference=False):
        r = self.set_pose(pose=pose_from_list(pose_list), set_reference=set_reference)
        if not r.success:
            raise RuntimeError('set_pose failed: ' + r.message)
        self.wait_frames(4)

    def take_desired(self, reference, mode='next_frame'):
        self.move(reference, set_reference=True)
        self.desired_image = self.last_image
        self.desired_depth = self.last_depth
        if mode == 'next_frame':
            r = self.set_desired(image=Image())
        else:
            r = self.set_desired(image=self.desired_image)
        if not r.success:
            raise RuntimeError('set_desired_image failed: ' + r.message)
        t_set = rospy.get_time()
        self.wait_frames(3)
        # the node takes the mean of desired_frames frames: the camera stays here until it has them
        # (a status of a frame after the call: the status topic can lag the images)
        self.wait_status(lambda s: s.header.stamp.to_sec() > t_set + 1e-6 and 'no desired image' not in s.message
                         and 'taking the desired image' not in s.message)

    def servo(self, start, time_limit=60.0, wall_limit=600.0):
        """Servo from `start` until converged or `time_limit` [s of ROS time]. Returns a dict."""
        self.move(start)
        self.initial_image = self.last_image
        self.log = []
        self.verdict = None  # the node's verdict of this run only
        self.recording = True
        t0, w0 = rospy.get_time(), time.time()
        r = self.start_srv(True)
        if not r.success:
            raise RuntimeError('start failed: ' + r.message)
        converged, state, iterations = False, 'timeout', 0
        while not rospy.is_shutdown():
            s = self.status
            if s is not None and s.state in (ServoStatus.CONVERGED, ServoStatus.STALLED, ServoStatus.AT_GOAL):
                converged, state, iterations = s.converged, s.state_name, s.iteration
                self.verdict = {'witness_mm': 1e3 * s.offset_linear, 'witness_deg': math.degrees(s.offset_angular),
                                'delta_mm': 1e3 * s.delta_linear, 'delta_deg': math.degrees(s.delta_angular),
                                'message': s.message}
                # converged, the law goes on until its twist settles (then zero): the camera at rest
                while not rospy.is_shutdown() and rospy.get_time() - t0 <= time_limit and \
                        time.time() - w0 <= wall_limit:
                    s = self.status
                    c = s.camera_velocity
                    if s.state != ServoStatus.CONVERGED or not any(
                            (c.linear.x, c.linear.y, c.linear.z, c.angular.x, c.angular.y, c.angular.z)):
                        break
                    time.sleep(0.005)
                break
            if rospy.get_time() - t0 > time_limit or time.time() - w0 > wall_limit:
                iterations = s.iteration if s is not None else 0
                break
            time.sleep(0.005)
        self.wait_frames(2)
        self.recording = False
        self.final_image = self.last_image
        self.start_srv(False)
        e = self.error
        return {'converged': converged, 'state': state, 'iterations': iterations,
                'translation_error_mm': 1e3 * e.translation if e else float('nan'),
                'rotation_error_deg': math.degrees(e.rotation) if e else float('nan'),
                'wall_time_s': time.time() - w0, 'verdict': self.verdict}

    def figure(self, path, title):
        """Figure like the paper's Figs. 2-4: velocities, cost, images and I - I*."""
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        it = [l[0] for l in self.log]
        v = np.array([l[2] for l in self.log]) if self.log else np.zeros((0, 6))
        cost = [l[1] for l in self.log]
        des = image_array(self.desired_image)
        ini = image_array(self.initial_image)
        fin = image_array(self.final_image)
        fig, ax = plt.subplots(2, 4, figsize=(18, 8))
        names = ['vx', 'vy', 'vz', 'wx', 'wy', 'wz']
        for k in range(6):
            ax[0, 0].plot(it, v[:, k] if len(v) else [], label=names[k])
        ax[0, 0].set_title('(a) camera velocity [m/s, rad/s]')
        ax[0, 0].set_xlabel('iteration')
        ax[0, 0].legend(ncol=2, fontsize=8)
        ax[0, 1].semilogy(it, np.maximum(cost, 1e-12))
        ax[0, 1].set_title('(b) cost (sum of Matusita distances)' if 'photometric' not in title else '(b) cost (MSE)')
        ax[0, 1].set_xlabel('iteration')
        show = lambda a, img, t: (a.imshow(img[:, :, ::-1] if img.ndim == 3 else img, cmap='gray', vmin=0, vmax=255),
                                  a.set_title(t), a.axis('off'))
        show(ax[0, 2], ini, '(c) initial image')
        show(ax[0, 3], des, '(d) desired image')
        diff = lambda a: np.clip(128 + 0.5 * (gray(a) - gray(des)), 0, 255)
        show(ax[1, 0], diff(ini), '(e) I - I* at the initial pose')
        show(ax[1, 1], diff(fin), '(f) I - I* at the end')
        if self.desired_depth is not None:
            z = np.frombuffer(self.desired_depth.data, np.float32).reshape(self.desired_depth.height, -1)
            im = ax[1, 2].imshow(z[:, :self.desired_depth.width], cmap='viridis')
            ax[1, 2].set_title("(g) the desired image's depth [m]")
            ax[1, 2].axis('off')
            fig.colorbar(im, ax=ax[1, 2], fraction=0.035)
        else:
            show(ax[1, 2], fin, '(g) final image')
        te = [1e3 * l[3] for l in self.log]
        re = [math.degrees(l[4]) for l in self.log]
        ax[1, 3].semilogy(it, np.maximum(te, 1e-6), label='translation [mm]')
        ax[1, 3].semilogy(it, np.maximum(re, 1e-6), label='rotation [deg]')
        ax[1, 3].set_title('(h) ground-truth pose error')
        ax[1, 3].set_xlabel('iteration')
        ax[1, 3].legend()
        fig.suptitle(title)
        fig.tight_layout()
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        fig.savefig(path, dpi=80)
        plt.close(fig)


def smoothness(velocities, max_linear, max_angular):
    """Per component: sign reversals between excursions beyond 10 % of the saturation (0: 0.01 m/s,
    0.03 rad/s), and the largest change from one command to the next (the first from rest);
    as hbvs::SmoothnessMeter."""
    thr = [0.1 * max_linear if max_linear > 0 else 0.01] * 3 + [0.1 * max_angular if max_angular > 0 else 0.03] * 3
    rev, jump = [0] * 6, [0.0] * 6
    sign, prev = [0] * 6, [0.0] * 6
    for v in velocities:
        for k in range(6):
            jump[k] = max(jump[k], abs(v[k] - prev[k]))
            s = 1 if v[k] > thr[k] else (-1 if v[k] < -thr[k] else 0)
            if s:
                if sign[k] and s != sign[k]:
                    rev[k] += 1
                sign[k] = s
            prev[k] = v[k]
    return rev, jump


def main():
    rospy.init_node('hbvs_positioning')
    reference = rospy.get_param('~reference', [0.0, 0.0, -0.8, 0.0, 0.0, 0.0])
    start = rospy.get_param('~start', [0.144, -0.177, -0.787, -28.0, -18.0, -2.4])
    time_limit = float(rospy.get_param('~time_limit', 60.0))
    results = rospy.get_param('~results_dir', '')
    feature = rospy.get_param('~feature', 'intensity')
    # interaction_depth desired / current (an RGB-D camera): the depth shown, the results named for it
    depth_mode = rospy.get_param('/hbvs_servo/interaction_depth', 'constant')
    name = feature if depth_mode == 'constant' else '%s_depth_%s' % (feature, depth_mode)
    run = PositioningRun(depth_topic='depth/image_raw' if depth_mode != 'constant' else None)
    run.take_desired(reference)
    res = run.servo(start, time_limit=time_limit)
    line = 'converged=%s state=%s iterations=%d translation_error_mm=%.3f rotation_error_deg=%.4f' % (
        'true' if res['converged'] else 'false', res['state'], res['iterations'], res['translation_error_mm'],
        res['rotation_error_deg'])
    rev, jump = smoothness([l[2] for l in run.log], float(rospy.get_param('/hbvs_servo/max_linear', 0.0)),
                           float(rospy.get_param('/hbvs_servo/max_angular', 0.0)))
    smooth = ('smoothness: sign reversals vx vy vz wx wy wz = %s; largest change per frame %.4f m/s, %.4f rad/s'
              % (' '.join(str(r) for r in rev), max(jump[:3]), max(jump[3:])))
    if results:
        os.makedirs(results, exist_ok=True)
        png = os.path.join(results, 'positioning_%s.png' % name)
        run.figure(png, 'hbvs positioning, feature %s%s: %s' % (
            feature, '' if depth_mode == 'constant' else ', per-pixel depth (%s)' % depth_mode, line))
        with open(os.path.join(results, 'positioning_%s.txt' % name), 'w') as f:
            f.write(line + '\n' + smooth + '\n')
        with open(os.path.join(results, 'positioning_%s.csv' % name), 'w') as f:
            f.write('iteration,cost,vx,vy,vz,wx,wy,wz,translation_error_m,rotation_error_rad,computation_time_s\n')
            for l in run.log:
                f.write('%d,%.9g,%s,%.9g,%.9g,%.6g\n' % (l[0], l[1], ','.join('%.9g' % x for x in l[2]), l[3], l[4],
                                                        l[5]))
        print('figure: %s' % png, flush=True)
    times = sorted(l[5] for l in run.log if l[5] > 0)
    if times:
        print('servo computation per image (image received -> twist published): median %.2f ms, 90%% %.2f ms'
              % (1e3 * times[len(times) // 2], 1e3 * times[int(0.9 * (len(times) - 1))]), flush=True)
    print(smooth, flush=True)
    print(line, flush=True)
    rospy.signal_shutdown('done')


if __name__ == '__main__':
    try:
        main()
    except (RuntimeError, rospy.ROSException) as e:
        print('positioning failed: %s' % e, file=sys.stderr)
        print('converged=false state=error iterations=0 translation_error_mm=nan rotation_error_deg=nan', flush=True)
        sys.exit(1)
