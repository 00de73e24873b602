/*
 * control_step.c -- example 10 ms control step of the pendubot firmware (STM32F103, Cortex-M3,
 * no FPU), using the generated gain header pdc_pendubot.h (pendubot export-header).
 *
 * The loop of Figure 4 of the paper:
 *
 *   1. heading from odometry           theta3 = (r / w) (theta_R - theta_L)
 *   2. premises                        z = [cos theta3, sin theta3]   (both in [-1, 1])
 *   3. PDC law on the tracking error   alpha = sum_i h_i(z) K_i (x - x_ref)
 *                                      (wheel accelerations [rad/s^2], u = +sum h K x)
 *   4. acceleration -> speed reference omega_ref[k+1] = omega[k] + Ts alpha[k]
 *      for each wheel; omega_ref goes to the motor's own PI speed loop, which runs much faster
 *      than 10 ms and is treated as ideal in the design.
 *
 * Call pendubot_control_step() once per sample period PDC_TS (10 ms), e.g. from a timer
 * interrupt, with the current state estimate (encoders, IMU, pendulum potentiometer) and the
 * reference state of the trajectory. Everything is single precision, with no dynamic memory and
 * no state kept between calls; sinf and cosf come from newlib's libm (link with -lm).
 */
#include <math.h>

#include "control_step.h"

/* Wheel radius r and track width w [m] (Table 2 of the paper). */
#ifndef PENDUBOT_WHEEL_RADIUS
#define PENDUBOT_WHEEL_RADIUS 0.0335f
#endif
#ifndef PENDUBOT_TRACK_WIDTH
#define PENDUBOT_TRACK_WIDTH 0.178f
#endif

/* State order of the design: x, y, theta1, theta2, omega_R, omega_L, omega1, omega2. */
#define PENDUBOT_OMEGA_R 4
#define PENDUBOT_OMEGA_L 5

#define PENDUBOT_PI 3.14159265f
#define PENDUBOT_TWO_PI 6.28318531f
#define PENDUBOT_INV_TWO_PI 0.159154943f

void pendubot_control_step(const float x[PDC_NX], const float x_ref[PDC_NX], float theta_R,
                           float theta_L, pendubot_step_result *out)
{
    float e[PDC_NX];
    float theta3;
    int j;

    /* 1. odometry; wrap so that sinf/cosf get a small argument (wheel angles grow without
     *    bound while driving; for long runs, difference the encoder counts in integers). */
    theta3 = (PENDUBOT_WHEEL_RADIUS / PENDUBOT_TRACK_WIDTH) * (theta_R - theta_L);
    theta3 -= PENDUBOT_TWO_PI * floorf((theta3 + PENDUBOT_PI) * PENDUBOT_INV_TWO_PI);
    out->theta3 = theta3;

    /* 2. premises */
    out->z[0] = cosf(theta3);
    out->z[1] = sinf(theta3);

    /* 3. PDC law on the state error */
    for (j = 0; j < PDC_NX; ++j) {
        e[j] = x[j] - x_ref[j];
    }
    pdc_control(e, out->z, out->alpha);

    /* 4. Figure 4: integrate the acceleration command into the next speed references */
    out->omega_ref[0] = x[PENDUBOT_OMEGA_R] + PDC_TS * out->alpha[0];
    out->omega_ref[1] = x[PENDUBOT_OMEGA_L] + PDC_TS * out->alpha[1];
}
