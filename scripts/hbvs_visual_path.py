#!/usr/bin/python3
"""Visual-path navigation with hbvs_sim (pioneer, lockstep) and hbvs_servo (path mode).

    record: drive the scripted corridor path and write the camera images, camera_info, tf and the
            ground-truth camera poses to a rosbag (what a user records while driving a real robot by
            hand: `rosbag record /image_raw /camera_info /tf /tf_static`);
    follow: from a start offset, under changed illumination and a moving occluder, let hbvs_servo
            follow the key-frames extracted from that bag (scripts/hbvs_keyframes.py), and measure
            key-frames reached, final position error and lateral deviation from the recorded path.

Used as a node by launch/visual_path_demo.launch (mode:=record only records), and imported by the
path-following rostest. Private parameters: ~mode (record | follow | both), ~bag, ~keyframes_dir,
~speed [m/s], ~rate [Hz], ~path [[length m, curvature 1/m], ...] (default: the corridor's L),
~origin [x, y, yaw_deg] where the recording starts, ~start [x, y, yaw_deg] where following starts,
~illumination, ~occluder, ~results_dir, ~time_limit."""
import math
import os
import subprocess
import sys
import threading
import time

import numpy as np
import rosbag
import rospy
from geometry_msgs.msg import PoseStamped, Twist
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage
from std_srvs.srv import SetBool

from hbvs.msg import ServoStatus
from hbvs.srv import SavePath, SetIllumination, SetPose

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hbvs_keyframes import image_array  # noqa: E402  (the scripts' one image decoder)

HERE = os.path.dirname(os.path.abspath(__file__))


def _package_dir():
    """The hbvs package (source, devel or install space), for config/scenes/corridor.yaml."""
    try:
        import rospkg
        return rospkg.RosPack().get_path('hbvs')
    except Exception:  # not on ROS_PACKAGE_PATH: the source tree this script sits in
        return os.path.join(HERE, '..')


CORRIDOR = os.path.join(_package_dir(), 'config', 'scenes', 'corridor.yaml')


def scene_path(name, scene_yaml=CORRIDOR):
    """The scripted drive `name` of a scene YAML's `paths:` block: (origin (x, y, yaw_deg),
    [(length [m], curvature [1/m]), ...])."""
    import yaml
    with open(scene_yaml) as f:
        p = yaml.safe_load(f)['paths'][name]
    return tuple(p['origin']), [tuple(s) for s in p['segments']]


ORIGIN, PATH = scene_path('full')  # 9 m along x, a left quarter turn of radius 1 m, 8 m along y


def base_pose(x, y, yaw_deg):
    p = PoseStamped().pose
    p.position.x, p.position.y = x, y
    p.orientation.z, p.orientation.w = math.sin(math.radians(yaw_deg) / 2), math.cos(math.radians(yaw_deg) / 2)
    return p


def curvature_at(s, path=PATH):
    for length, k in path:
        if s < length:
            return k
        s -= length
    return None  # past the end


class VisualPath:
    def __init__(self):
        self.lock = threading.Lock()
        self.poses = {}  # stamp ns -> (x, y, z)
        self.pose_msgs = {}
        self.on_image = None
        self.status = None
        self.cmd = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        rospy.Subscriber('/hbvs_sim/camera_pose', PoseStamped, self._pose, queue_size=50)
        rospy.Subscriber('image_raw', Image, self._image, queue_size=5)
        self.infos, self.tfs = {}, {}  # stamp ns -> CameraInfo / TFMessage, kept for the bag
        rospy.Subscriber('camera_info', CameraInfo, self._info, queue_size=50)
        rospy.Subscriber('/tf', TFMessage, self._tf, queue_size=50)
        rospy.Subscriber('/hbvs_servo/status', ServoStatus, self._status, queue_size=50)
        # The servo's cmd_vel is remapped to servo_cmd_vel and relayed only while following, so
        # that its zero twists while idle do not fight the recording drive in lockstep.
        self.relay = False
        self.status_log = []
        rospy.Subscriber('servo_cmd_vel', Twist, lambda m: self.relay and self.cmd.publish(m), queue_size=10)
        for s in ('/hbvs_sim/set_pose', '/hbvs_sim/set_illumination'):
            rospy.wait_for_service(s, 60)
        self.set_pose = rospy.ServiceProxy('/hbvs_sim/set_pose', SetPose)
        self.set_illum = rospy.ServiceProxy('/hbvs_sim/set_illumination', SetIllumination)
        self.frames = 0
        self.last_image = None

    def _pose(self, m):
        with self.lock:
            p = m.pose.position
            self.poses[m.header.stamp.to_nsec()] = (p.x, p.y, p.z)
            self.pose_msgs[m.header.stamp.to_nsec()] = m

    def _info(self, m):
        with self.lock:
            self.infos[m.header.stamp.to_nsec()] = m

    def _tf(self, m):
        if m.transforms:
            with self.lock:
                self.tfs[m.transforms[0].header.stamp.to_nsec()] = m

    def _image(self, m):
        self.last_image = m
        self.frames += 1
        cb = self.on_image
        if cb:
            cb(m)

    def _status(self, m):
        self.status = m
        if self.relay:
            with self.lock:
                pos = self.poses.get(m.header.stamp.to_nsec())
            self.status_log.append((m.header.stamp.to_sec(), m.keyframe_index, m.state, m.cost,
                                    m.command.angular.z, pos[0] if pos else float('nan'),
                                    pos[1] if pos else float('nan'), m.message))

    def wait_frames(self, n, timeout=60):
        target, t0 = self.frames + n, time.time()
        while self.frames < target:
            if time.time() - t0 > timeout or rospy.is_shutdown():
                raise RuntimeError('no images from hbvs_sim')
            time.sleep(0.002)

    def record(self, bag_path, speed=0.3, rate=10.0, path=PATH, origin=(0.0, 0.0, 0.0)):
        """Drives the scripted `path` (length, curvature) from `origin` (x, y, yaw_deg) at `speed`,
        one reply per frame, and writes the bag."""
        self.set_illum(scale=1.0, ramp_per_second=0.0, occluder=0)
        self.set_pose(pose=base_pose(*origin), set_reference=True)
        self.wait_frames(4)
        os.makedirs(os.path.dirname(os.path.abspath(bag_path)), exist_ok=True)
        bag = rosbag.Bag(bag_path, 'w')
        state = {'s': 0.0, 'done': False, 'n': 0}
        stamps = []

        def reply(img):
            if state['done']:
                return
            k = curvature_at(state['s'], path)
            t = Twist()
            if k is not None:
                t.linear.x, t.angular.z = speed, speed * k
            bag.write('/image_raw', img, img.header.stamp)
            stamps.append(img.header.stamp)
            state['n'] += 1
            self.cmd.publish(t)
            state['s'] += speed / rate
            # Last: the main thread reads `stamps` as soon as it sees 'done'.
            state['done'] = k is None
        self.on_image = reply
        total = sum(l for l, _ in path)
        t0 = time.time()
        while not state['done'] and not rospy.is_shutdown():
            if time.time() - t0 > 600:
                raise RuntimeError('recording did not finish')
            time.sleep(0.01)
        self.on_image = None  # the last reply was already a zero twist; another message would be
        # taken by the lockstep simulator as the reply to a later frame.
        # camera_info, tf and the ground-truth pose of a frame may arrive after its image: wait for
        # all of them, then write them (rosbag indexes by time, so the order of writing does not matter).
        t0 = time.time()
        while time.time() - t0 < 5.0:
            with self.lock:
                missing = [t for t in stamps if any(t.to_nsec() not in d for d in (self.pose_msgs, self.infos, self.tfs))]
            if not missing:
                break
            time.sleep(0.01)
        if missing:
            bag.close()
            raise RuntimeError('no ground-truth pose, camera_info or tf for %d recorded frames' % len(missing))
        with self.lock:
            for t in stamps:
                bag.write('/hbvs_sim/camera_pose', self.pose_msgs[t.to_nsec()], t)
                bag.write('/camera_info', self.infos[t.to_nsec()], t)
                bag.write('/tf', self.tfs[t.to_nsec()], t)
        bag.close()
        return {'frames': state['n'], 'length_m': total}

    def follow(self, keyframes_dir, start=(0.0, 0.05, 3.0), illumination=0.6, occluder=True, time_limit=200.0):
        """Follows the key-frames; returns the metrics and keeps the trajectory for the figure."""
        import yaml
        idx = yaml.safe_load(open(os.path.join(keyframes_dir, 'keyframes.yaml')))
        self.kfs = idx['keyframes']
        load = rospy.ServiceProxy('/hbvs_servo/load_keyframes', SavePath)
        start_srv = rospy.ServiceProxy('/hbvs_servo/start', SetBool)
        rospy.wait_for_service('/hbvs_servo/load_keyframes', 60)
        start_srv(False)
        self.set_illum(scale=illumination, ramp_per_second=0.0, occluder=1 if occluder else 0)
        self.set_pose(pose=base_pose(*start), set_reference=False)
        self.wait_frames(4)
        r = load(path=os.path.join(keyframes_dir, 'keyframes.yaml'))
        if not r.success:
            raise RuntimeError(r.message)
        self.wait_frames(2)
        self.track, self.kf_seq, self.snapshots = [], [], {}
        with self.lock:
            self.poses.clear()
        self.relay = True
        start_srv(True)
        t0, w0 = rospy.get_time(), time.time()
        last_kf = -1
        while not rospy.is_shutdown():
            s = self.status
            if s is not None and s.keyframe_index != last_kf and s.state == ServoStatus.SERVOING:
                last_kf = s.keyframe_index
                self.kf_seq.append(last_kf)
                self.snapshots[last_kf] = self.last_image
            if s is not None and s.state == ServoStatus.CONVERGED and last_kf >= 0:
                break
            if rospy.get_time() - t0 > time_limit or time.time() - w0 > 900:
                break
            time.sleep(0.002)
        self.wait_frames(2)
        start_srv(False)
        self.relay = False
        with self.lock:
            self.track = [self.poses[k] for k in sorted(self.poses)]
        rec = np.array([k['pose'][:2] for k in self.kfs if 'pose' in k])
        trk = np.array([p[:2] for p in self.track])
        in_order = all(b == a + 1 for a, b in zip(self.kf_seq, self.kf_seq[1:]))
        reached = (max(self.kf_seq) + 1) if self.kf_seq else 0
        final_err = float(np.linalg.norm(trk[-1] - rec[-1])) if len(trk) and len(rec) else float('nan')
        return {'keyframes_reached': reached, 'keyframes': len(self.kfs), 'in_order': in_order,
                'final_position_error_m': final_err,
                'max_lateral_deviation_m': max_deviation(trk, rec),
                'wall_time_s': time.time() - w0}

    def write_log(self, path):
        """The per-frame log of the last follow() as CSV."""
        with open(path, 'w') as f:
            f.write('stamp,keyframe,state,cost,angular_z,x,y,message\n')
            for r in self.status_log:
                f.write('%.3f,%d,%d,%.6g,%.5f,%.4f,%.4f,"%s"\n' % r)

    def figure(self, path, keyframes_dir, title):
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        import cv2
        rec = np.array([k['pose'][:2] for k in self.kfs if 'pose' in k])
        trk = np.array([p[:2] for p in self.track])
        picks = sorted(self.snapshots)[::max(1, len(self.snapshots) // 5)][:5]
        fig = plt.figure(figsize=(4 + 3 * len(picks), 9))
        ax = fig.add_subplot(1, len(picks) + 2, (1, 2))
        walls = [((-1, -1), (11, -1)), ((-1, 1), (9, 1)), ((9, 1), (9, 11)), ((11, -1), (11, 11)), ((-1, -1), (-1, 1)),
                 ((9, 11), (11, 11))]
        for a, b in walls:
            ax.plot([a[0], b[0]], [a[1], b[1]], 'k-', lw=2)
        ax.plot(rec[:, 0], rec[:, 1], 'o-', ms=3, label='recorded (key-frames)')
        ax.plot(trk[:, 0], trk[:, 1], '-', label='followed')
        ax.set_aspect('equal')
        ax.set_title('trajectories seen from above [m]')
        ax.legend(loc='upper left')
        for j, k in enumerate(picks):
            kf = cv2.imread(os.path.join(keyframes_dir, self.kfs[k]['file']), cv2.IMREAD_GRAYSCALE)
            m = self.snapshots[k]
            cur = image_array(m)
            cur = cur.mean(axis=2) if cur.ndim == 3 else cur
            for row, (img, name) in enumerate(((kf, 'key-frame %d' % k), (cur, 'current view'),
                                               (np.clip(128 + 0.5 * (cur.astype(float) - kf), 0, 255), 'difference'))):
                a = fig.add_subplot(3, len(picks) + 2, row * (len(picks) + 2) + 3 + j)
                a.imshow(img, cmap='gray', vmin=0, vmax=255)
                a.set_title(name, fontsize=9)
                a.axis('off')
        fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(path, dpi=70)
        plt.close(fig)


def max_deviation(track, recorded):
    """Largest distance from a followed position to the recorded polyline [m]."""
    if len(track) == 0 or len(recorded) < 2:
        return float('nan')
    a, b = recorded[:-1], recorded[1:]
    ab = b - a
    L2 = np.maximum((ab ** 2).sum(axis=1), 1e-12)
    worst = 0.0
    for p in track:
        t = np.clip(((p - a) * ab).sum(axis=1) / L2, 0.0, 1.0)
        d = np.sqrt((((a + t[:, None] * ab) - p) ** 2).sum(axis=1)).min()
        worst = max(worst, float(d))
    return worst


def extract_keyframes(bag, out_dir, rate=1.5):
    r = subprocess.run([sys.executable, os.path.join(HERE, 'hbvs_keyframes.py'), bag, out_dir, '--rate', str(rate),
                        '--last'],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip())
    return r.stdout.strip()


def main():
    rospy.init_node('hbvs_visual_path')
    mode = rospy.get_param('~mode', 'both')
    results = rospy.get_param('~results_dir', os.path.join(HERE, '..', 'results'))
    bag = rospy.get_param('~bag', os.path.join(results, 'visual_path.bag'))
    kdir = rospy.get_param('~keyframes_dir', os.path.join(results, 'visual_path_keyframes'))
    speed = float(rospy.get_param('~speed', 0.3))
    rate = float(rospy.get_param('~rate', 10.0))
    path = [tuple(x) for x in rospy.get_param('~path', [list(x) for x in PATH])]
    origin = rospy.get_param('~origin', list(ORIGIN))
    vp = VisualPath()
    if mode in ('record', 'both'):
        r = vp.record(bag, speed=speed, rate=rate, path=path, origin=origin)
        print('recorded %d frames along %.1f m into %s' % (r['frames'], r['length_m'], bag), flush=True)
        print(extract_keyframes(bag, kdir), flush=True)
    if mode in ('follow', 'both'):
        start = rospy.get_param('~start', [0.0, 0.05, 3.0])
        res = vp.follow(kdir, start=start, illumination=float(rospy.get_param('~illumination', 0.6)),
                        occluder=bool(rospy.get_param('~occluder', True)),
                        time_limit=float(rospy.get_param('~time_limit', 200.0)))
        line = 'keyframes_reached=%d/%d final_position_error_m=%.3f max_lateral_deviation_m=%.3f' % (
            res['keyframes_reached'], res['keyframes'], res['final_position_error_m'], res['max_lateral_deviation_m'])
        os.makedirs(results, exist_ok=True)
        vp.write_log(os.path.join(results, 'visual_path.csv'))
        png = os.path.join(results, 'visual_path.png')
        vp.figure(png, kdir, 'hbvs visual path (hog, illumination 60 %%, occluder): %s' % line)
        print('figure: %s' % png, flush=True)
        print(line, flush=True)
    rospy.signal_shutdown('done')


if __name__ == '__main__':
    try:
        main()
    except (RuntimeError, rospy.ROSException) as e:
        print('visual path failed: %s' % e, file=sys.stderr)
        sys.exit(1)
