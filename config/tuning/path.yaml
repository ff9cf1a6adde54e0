# hbvs_servo: measured defaults of key-frame navigation (path mode). Change them with docs/method.md in hand (and the
# measurement behind each in docs/results.md); a user sets config/servo.yaml. Loaded beside it by every launch file.
# The pacing follows the images' stamps [s], whatever the frame rate or the frames dropped.
keyframe_switch_ratio: 0.9   # move on to key-frame k+1 when cost(k+1) < this x cost(k) ...
keyframe_min_time: 0.3   # ... but not before this long on key-frame k (no skipping ahead) [s] ...
keyframe_max_time: 1.0   # ... and after this long in any case (0: never) [s]; ~1.5 x the recorded key-frame interval
keyframe_end_time: 0.3   # last key-frame: finished when its cost has not decreased for this long (or after keyframe_max_time) [s]
keyframe_decision_cells: 0.75  # switch/end decisions on the best-matching fraction of the cells (occluders)
keyframe_lookahead: 1.0  # yaw law on cost(k) + this x cost(k+1) (0: the current key-frame only)
keyframe_feedforward: true   # add the key-frames' own yaw change / stamp interval (needs 'stamp' per key-frame)
keyframe_min_yaw_confidence: 0.5  # an interval's yaw feeds forward only with this confidence [0, 1] (a moving
                         # foreground, a textureless or repetitive view score low; those intervals get feedback only)
keyframe_lost_confidence: 0.5  # where on the path: at the start (and when lost) the whole key-frame set is searched;
                         # below this match confidence [0, 1) the robot stops, 0.5 s below it it is lost (state lost, zero
                         # twist) until a view matches again; the command grows to all of it at halfway to 1 (0: never lost)
keyframe_compensate_forward: true  # solve the yaw for the image change the forward motion does not explain
recording_speed: 0.0     # forward speed of the recording [m/s] (0: forward_speed); scales the feed-forward
