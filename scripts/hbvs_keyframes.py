#!/usr/bin/python3
"""Extracts key-frames from a rosbag of camera images at a fixed rate (paper, V-C: 1.5 Hz).

    scripts/hbvs_keyframes.py BAG OUT_DIR [--topic /image_raw] [--rate 1.5]
                              [--pose-topic /hbvs_sim/camera_pose] [--last]

Writes OUT_DIR/kf_NNNN.png (mono8 as gray, colour as BGR) and OUT_DIR/keyframes.yaml:

    rate: 1.5                 # [Hz]
    topic: /image_raw
    keyframes:
      - {index: 0, file: kf_0000.png, stamp: 1.0, pose: [x, y, z, qx, qy, qz, qw]}   # pose: if recorded

The first image is a key-frame; then each first image whose stamp is at least 1/rate after the
previous key-frame's; with --last, the bag's last image ends the set, so that a followed path ends
where the recording ended (it replaces the last sampled key-frame when that one is less than half a
period before it: two nearly equal key-frames would make the switch between them arbitrary). The pose is the latest message of --pose-topic (geometry_msgs/PoseStamped) at or
before the image's stamp, when that topic is in the bag. Exit status 1 with a message on a missing
bag, topic, or an empty selection."""
import argparse
import bisect
import os
import sys

import numpy as np


def image_array(msg):
    """sensor_msgs/Image (mono8, bgr8, rgb8, bgra8, rgba8) -> numpy uint8 array, BGR for colour: the one
    decoder of the hbvs scripts. Not cv_bridge.CvBridge: Debian's Python cv_bridge ignores `step`, so
    rows with padding would be misread; raises ValueError naming the encoding or the size problem."""
    enc = msg.encoding
    ch = {'mono8': 1, 'bgr8': 3, 'rgb8': 3, 'bgra8': 4, 'rgba8': 4}.get(enc)
    if ch is None:
        raise ValueError('unsupported encoding %s (mono8, bgr8, rgb8, bgra8, rgba8)' % enc)
    a = np.frombuffer(msg.data, np.uint8)
    if a.size < msg.step * msg.height or msg.step < msg.width * ch:
        raise ValueError('malformed image (%dx%d %s, step %d, %d bytes)' % (msg.width, msg.height, enc, msg.step,
                                                                          a.size))
    a = a[:msg.step * msg.height].reshape(msg.height, msg.step)[:, :msg.width * ch]
    if ch == 1:
        return a.reshape(msg.height, msg.width)
    a = a.reshape(msg.height, msg.width, ch)[:, :, :3]
    return a[:, :, ::-1] if enc.startswith('rgb') else a


def write_png(path, a):
    import cv2
    if not cv2.imwrite(path, a):
        raise IOError('cannot write %s' % path)


def extract(bag_path, out_dir, topic='/image_raw', rate=1.5, pose_topic='/hbvs_sim/camera_pose', last_image=False):
    import rosbag
    if not rate > 0:
        raise ValueError('rate must be > 0, got %s' % rate)
    if not os.path.exists(bag_path):
        raise IOError('no such bag: %s' % bag_path)
    os.makedirs(out_dir, exist_ok=True)
    period = 1.0 / rate
    with rosbag.Bag(bag_path) as bag:
        topics = bag.get_type_and_topic_info().topics
        if topic not in topics:
            raise ValueError('topic %s not in %s (has: %s)' % (topic, bag_path, ', '.join(sorted(topics))))
        poses = []  # (stamp, pose), in stamp order
        if pose_topic in topics:
            for _, msg, _ in bag.read_messages(topics=[pose_topic]):
                p = msg.pose
                poses.append((msg.header.stamp.to_sec(), [p.position.x, p.position.y, p.position.z, p.orientation.x,
                                                          p.orientation.y, p.orientation.z, p.orientation.w]))
            poses.sort(key=lambda x: x[0])
        pose_stamps = [x[0] for x in poses]
        keyframes, last = [], None

        def add(msg, stamp):
            name = 'kf_%04d.png' % len(keyframes)
            write_png(os.path.join(out_dir, name), image_array(msg))
            kf = {'index': len(keyframes), 'file': name, 'stamp': stamp}
            i = bisect.bisect_right(pose_stamps, stamp + 1e-9) - 1
            if i >= 0:
                kf['pose'] = poses[i][1]
            keyframes.append(kf)

        final = None
        for _, msg, _ in bag.read_messages(topics=[topic]):
            stamp = msg.header.stamp.to_sec()
            final = (msg, stamp)
            if last is not None and stamp < last + period - 1e-9:
                continue
            add(msg, stamp)
            last = stamp
            final = None
        if last_image and final is not None:
            if len(keyframes) > 1 and final[1] < keyframes[-1]['stamp'] + 0.5 * period:
                os.remove(os.path.join(out_dir, keyframes.pop()['file']))
            add(*final)
    if not keyframes:
        raise ValueError('no image on %s in %s' % (topic, bag_path))
    with open(os.path.join(out_dir, 'keyframes.yaml'), 'w') as f:
        f.write('# key-frames extracted by hbvs_keyframes.py from %s\n' % os.path.abspath(bag_path))
        f.write('rate: %g\ntopic: %s\nkeyframes:\n' % (rate, topic))
        for kf in keyframes:
            f.write('  - {index: %d, file: %s, stamp: %.9f' % (kf['index'], kf['file'], kf['stamp']))
            if 'pose' in kf:
                f.write(', pose: [%s]' % ', '.join('%.9g' % x for x in kf['pose']))
            f.write('}\n')
    return keyframes


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('bag')
    ap.add_argument('out_dir')
    ap.add_argument('--topic', default='/image_raw')
    ap.add_argument('--rate', type=float, default=1.5, help='key-frames per second of recording [Hz]')
    ap.add_argument('--pose-topic', default='/hbvs_sim/camera_pose')
    ap.add_argument('--last', action='store_true', help='make the last image a key-frame too')
    a = ap.parse_args()
    try:
        kfs = extract(a.bag, a.out_dir, a.topic, a.rate, a.pose_topic, a.last)
    except (IOError, ValueError) as e:
        print('hbvs_keyframes: %s' % e, file=sys.stderr)
        return 1
    print('hbvs_keyframes: %d key-frames at %g Hz written to %s' % (len(kfs), a.rate, a.out_dir))
    return 0


if __name__ == '__main__':
    sys.exit(main())
