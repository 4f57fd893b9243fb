/* est_pose.h - the start pose option shared by qmb-estimator and qmb-replay,
 * and the help text of it and of --model. */
#ifndef EST_POSE_H
#define EST_POSE_H

#include <stdio.h>

/* "X,Y,Z,QW,QX,QY,QZ": seven finite numbers (|x| <= 1e6), the quaternion of
 * norm 0.9 .. 1.1 (normalised). On error a usage error naming opt (exit 2). */
void est_parse_pose(const char *opt, const char *s, double pos[3], double quat[4]);

/* the help text of --model NAME (the model sets, est_model_list) and of
 * --start-pose, whose last line is note (when the pose is used) */
void est_usage_model_pose(FILE *fp, const char *note);

#endif /* EST_POSE_H */
