/*
 * certified_step.c -- 10 ms control step of the certified design (pendubot.certified_design)
 * for the STM32F103 (Cortex-M3, no FPU). Single precision, no dynamic memory, no static state
 * (the delayed build below keeps its memory in the caller's cert_step_memory).
 *
 *   1. coordinate change (docs/pendubot/beyond.md): the look-ahead point d ahead of the axle,
 *      body frame, relative to the reference robot:
 *        e   = R(theta3)^T [(p - p_ref) + (d - P)(u(theta3) - u(theta3_ref))]
 *        eps = omega - J_d^-1 R(theta3_ref - theta3) J_d omega_ref
 *   2. premise zeta = (r/w)(omega_R - omega_L), clamped to [-Omega, Omega] (flag in_region)
 *   3. PDC law alpha_fb = sum_i h_i(zeta) K_i z (generated cert_control)
 *   4. feed-forward alpha_ff = d/dt of the wheel reference at the actual heading (zero in
 *      regulation), alpha = alpha_fb + alpha_ff
 *   5. Figure 4: omega_ref[k+1] = omega[k] + Ts alpha[k] for each motor's speed loop.
 *
 * With J_d = [[a, a], [b, -b]], a = r/2, b = r d / w:  J_d^-1 = [[1/(2a), 1/(2b)], [1/(2a), -1/(2b)]].
 *
 * Built with a delayed design's gains (CERT_NX = 8 + CERT_NU, certified_step.h: CERT_DELAYED),
 * steps 3 and 5 become those of the design with one sample of computation delay: the law acts on
 * xi = (z, u_fb[k-1]) and remembers u_fb[k] in the caller's cert_step_memory, and step 5 uses
 * the last step's command, omega_ref = omega[k] + Ts alpha[k-1]; the command alpha[k] computed
 * here is applied from the next step (the memory keeps it).
 */
#include <math.h>

#include "certified_step.h"

#define CS_A (0.5f * CERT_WHEEL_RADIUS)
#define CS_B (CERT_WHEEL_RADIUS * CERT_LOOKAHEAD / CERT_TRACK_WIDTH)

/* q = J_d^-1 R(c, s) J_d v */
static void cs_rotate_wheels(float c, float s, const float v[2], float q[2])
{
    const float vf = CS_A * (v[0] + v[1]);
    const float vl = CS_B * (v[0] - v[1]);
    const float rf = c * vf - s * vl;
    const float rl = s * vf + c * vl;
    q[0] = rf * (0.5f / CS_A) + rl * (0.5f / CS_B);
    q[1] = rf * (0.5f / CS_A) - rl * (0.5f / CS_B);
}

/* Steps 1, 2 and 4: out->z, out->zeta, out->in_region, the feed-forward ff; returns the
 * clamped premise. */
static float cs_coordinates(const float x[CERT_NZS], float theta3, const float ref[8],
                            cert_step_result *out, float ff[2])
{
    const float c3 = cosf(theta3), s3 = sinf(theta3);
    const float cr = cosf(ref[2]), sr = sinf(ref[2]);
    const float dd = CERT_LOOKAHEAD - CERT_POINT_P;
    /* R(theta_ref - theta3): cos and sin of the difference */
    const float cd = cr * c3 + sr * s3, sd = sr * c3 - cr * s3;
    float w_star[2], ex, ey, zeta, rate;

    /* 1. coordinates */
    ex = (x[0] - ref[0]) + dd * (c3 - cr);
    ey = (x[1] - ref[1]) + dd * (s3 - sr);
    out->z[0] = c3 * ex + s3 * ey;
    out->z[1] = -s3 * ex + c3 * ey;
    out->z[2] = x[2];
    out->z[3] = x[3];
    cs_rotate_wheels(cd, sd, &ref[4], w_star);
    out->z[4] = x[4] - w_star[0];
    out->z[5] = x[5] - w_star[1];
    out->z[6] = x[6];
    out->z[7] = x[7];

    /* 2. premise */
    zeta = (CERT_WHEEL_RADIUS / CERT_TRACK_WIDTH) * (x[4] - x[5]);
    out->in_region = (zeta <= CERT_HEADING_RATE_MAX && zeta >= -CERT_HEADING_RATE_MAX);
    out->zeta = zeta;
    if (zeta > CERT_HEADING_RATE_MAX) {
        zeta = CERT_HEADING_RATE_MAX;
    } else if (zeta < -CERT_HEADING_RATE_MAX) {
        zeta = -CERT_HEADING_RATE_MAX;
    }

    /* 4. feed-forward: J_d^-1 [(rate_ref - rate) S R J_d omega_ref + R J_d alpha_ref] */
    rate = ref[3] - out->zeta;
    {
        const float vf = CS_A * (ref[4] + ref[5]), vl = CS_B * (ref[4] - ref[5]);
        const float af = CS_A * (ref[6] + ref[7]), al = CS_B * (ref[6] - ref[7]);
        const float rvf = cd * vf - sd * vl, rvl = sd * vf + cd * vl;
        const float qf = rate * (-rvl) + (cd * af - sd * al);
        const float ql = rate * rvf + (sd * af + cd * al);
        ff[0] = qf * (0.5f / CS_A) + ql * (0.5f / CS_B);
        ff[1] = qf * (0.5f / CS_A) - ql * (0.5f / CS_B);
    }
    return zeta;
}

#ifndef CERT_DELAYED
void cert_control_step(const float x[CERT_NZS], float theta3, const float ref[8],
                       cert_step_result *out)
{
    float ff[2];
    int i;
    const float zeta = cs_coordinates(x, theta3, ref, out, ff);

    /* 3. PDC law */
    cert_control(out->z, &zeta, out->alpha);
    for (i = 0; i < CERT_NU; ++i) {
        out->alpha[i] += ff[i];
        /* 5. Figure 4 integration */
        out->omega_ref[i] = x[4 + i] + CERT_TS * out->alpha[i];
    }
}
#else
void cert_step_reset(cert_step_memory *mem)
{
    int i;
    for (i = 0; i < CERT_NU; ++i) {
        mem->u_prev[i] = 0.0f;
        mem->alpha_prev[i] = 0.0f;
    }
}

void cert_control_step(const float x[CERT_NZS], float theta3, const float ref[8],
                       cert_step_memory *mem, cert_step_result *out)
{
    float ff[2], xi[CERT_NX], fb[CERT_NU];
    int i;
    float zeta;

    /* 5. Figure 4 with the command of the last step (in force from now on) */
    cert_delayed_speed_ref(x, mem, out->omega_ref);
    zeta = cs_coordinates(x, theta3, ref, out, ff);

    /* 3. the law on xi = (z, u_fb[k-1]) */
    for (i = 0; i < CERT_NZS; ++i) {
        xi[i] = out->z[i];
    }
    for (i = 0; i < CERT_NU; ++i) {
        xi[CERT_NZS + i] = mem->u_prev[i];
    }
    cert_control(xi, &zeta, fb);
    for (i = 0; i < CERT_NU; ++i) {
        out->alpha[i] = fb[i] + ff[i];
        mem->u_prev[i] = fb[i];
        mem->alpha_prev[i] = out->alpha[i];
    }
}
#endif
