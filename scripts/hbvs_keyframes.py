#!/usr/bin/python3
"""Extracts key-frames from a rosbag of camera images at a fixed rate (paper, V-C: 1.5 Hz).

    scripts/hbvs_keyframes.py BAG OUT_DIR [--topic /image_raw] [--rate 1.5] [--change C [--min-gap 0.3]]
                              [--pose-topic /hbvs_sim/camera_pose] [--last]

Writes OUT_DIR/kf_NNNN.png (mono8 as gray, colour as BGR) and OUT_DIR/keyframes.yaml:

    rate: 1.5                 # [Hz]
    topic: /image_raw
    keyframes:
      - {index: 0, file: kf_0000.png, stamp: 1.0, pose: [x, y, z, qx, qy, qz, qw]}   # pose: if recorded

The first image is a key-frame; then each first image whose stamp is at least 1/rate after the
previous key-frame's; with --last, the bag's last image ends the set, so that a followed path ends
where the recording ended (it replaces the last sampled key-frame when that one is less than half a
period before it: two nearly equal key-frames would make the switch between them arbitrary). With
--change C in (0, 1), key-frames by content too: also each image whose match with the previous
key-frame has fallen below C (the path follower's own measure, hbvs::PathLocaliser's PlaceMatch
confidence: more key-frames where the view changes fast, a wall close ahead, a turn), but no sooner
than --min-gap seconds after the previous one (the follower's keyframe_min_time: it spends at least that
long on a key-frame). The pose is the latest message of --pose-topic (geometry_msgs/PoseStamped) at or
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


def reduced(a):
    """An image as hbvs::PathLocaliser reduces it: gray, block means to 64 columns, zero-mean (float64)."""
    g = a.astype(np.float64)
    if g.ndim == 3:
        g = g[:, :, 0] * 0.114 + g[:, :, 1] * 0.587 + g[:, :, 2] * 0.299  # BGR, as cv::COLOR_BGR2GRAY
    block = max(1, g.shape[1] // 64)
    rows, cols = g.shape[0] // block, g.shape[1] // block
    r = g[:rows * block, :cols * block].reshape(rows, block, cols, block).mean(axis=(1, 3))
    return r - r.mean()


def place_confidence(a, b):
    """hbvs::PlaceMatch::confidence of two reduced images: the best normalised cross-correlation over
    horizontal shifts within 1/8 of the width, negative ones 0."""
    cols = a.shape[1]
    best = -1.0
    for s in range(-(cols // 8), cols // 8 + 1):
        u0, u1 = max(0, -s), min(cols, cols - s)
        x, y = a[:, u0:u1], b[:, u0 + s:u1 + s]
        n = x.size
        va, vb = (x * x).sum() - x.sum() ** 2 / n, (y * y).sum() - y.sum() ** 2 / n
        if va > 1e-6 * n and vb > 1e-6 * n:
            best = max(best, ((x * y).sum() - x.sum() * y.sum() / n) / np.sqrt(va * vb))
    return max(0.0, best)


def extract(bag_path, out_dir, topic='/image_raw', rate=1.5, pose_topic='/hbvs_sim/camera_pose', last_image=False,
            change=0.0, min_gap=0.3):
    import rosbag
    if not rate > 0:
        raise ValueError('rate must be > 0, got %s' % rate)
    if not 0.0 <= change < 1.0:
        raise ValueError('change must be in (0, 1) (0: the rate alone), got %s' % change)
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
        keyframes, last, last_small = [], None, [None]

        def add(msg, stamp):
            name = 'kf_%04d.png' % len(keyframes)
            a = image_array(msg)
            write_png(os.path.join(out_dir, name), a)
            last_small[0] = reduced(a) if change > 0 else None
            kf = {'index': len(keyframes), 'file': name, 'stamp': stamp}
            i = bisect.bisect_right(pose_stamps, stamp + 1e-9) - 1
            if i >= 0:
                kf['pose'] = poses[i][1]
            keyframes.append(kf)

        final = None
        for _, msg, _ in bag.read_messages(topics=[topic]):
            stamp = msg.header.stamp.to_sec()
            final = (msg, stamp)
            if last is not None and stamp < last + period - 1e-9 and not (
                    change > 0 and stamp >= last + min_gap - 1e-9 and
                    place_confidence(reduced(image_array(msg)), last_small[0]) < change):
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
        f.write('rate: %g\n' % rate)
        if change > 0:
            f.write('change: %g\n' % change)
        f.write('topic: %s\nkeyframes:\n' % topic)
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
    ap.add_argument('--change', type=float, default=0.0,
                    help='also a key-frame where the match with the previous one fell below this, in (0, 1) (0: off)')
    ap.add_argument('--min-gap', type=float, default=0.3,
                    help='--change: no sooner than this after the previous key-frame [s] (keyframe_min_time)')
    ap.add_argument('--pose-topic', default='/hbvs_sim/camera_pose')
    ap.add_argument('--last', action='store_true', help='make the last image a key-frame too')
    a = ap.parse_args()
    try:
        kfs = extract(a.bag, a.out_dir, a.topic, a.rate, a.pose_topic, a.last, a.change, a.min_gap)
    except (IOError, ValueError) as e:
        print('hbvs_keyframes: %s' % e, file=sys.stderr)
        return 1
    print('hbvs_keyframes: %d key-frames at %g Hz written to %s' % (len(kfs), a.rate, a.out_dir))
    return 0


if __name__ == '__main__':
    sys.exit(main())
