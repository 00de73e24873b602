/*
 * control_step.h -- interface of the example 10 ms pendubot control step (control_step.c).
 * Needs the generated gain header pdc_pendubot.h (pendubot export-header).
 */
#ifndef PENDUBOT_CONTROL_STEP_H
#define PENDUBOT_CONTROL_STEP_H

#include "pdc_pendubot.h"

/* Results of one step (also useful for logging). */
typedef struct {
    float theta3;              /* heading [rad] from odometry, wrapped to [-pi, pi) */
    float z[PDC_NZ];           /* premises cos(theta3), sin(theta3) */
    float alpha[PDC_NU];       /* PDC command: wheel accelerations alpha_R, alpha_L [rad/s^2] */
    float omega_ref[PDC_NU];   /* wheel speed references for the PI loops at k + 1 [rad/s] */
} pendubot_step_result;

/*
 * One control step, to be called every PDC_TS seconds (10 ms).
 *   x       state estimate [x, y, theta1, theta2, omega_R, omega_L, omega1, omega2]
 *   x_ref   reference state of the trajectory (same order)
 *   theta_R, theta_L  wheel angles from the encoders [rad]
 */
void pendubot_control_step(const float x[PDC_NX], const float x_ref[PDC_NX], float theta_R,
                           float theta_L, pendubot_step_result *out);

#endif /* PENDUBOT_CONTROL_STEP_H */
