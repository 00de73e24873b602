/*
 * certified_step.h -- the 10 ms control step of the certified design (certified_step.c).
 * Needs the generated headers cert_pendubot.h (gains, memberships, cert_control) and
 * cert_pendubot_geometry.h (r, w, P, the look-ahead d, the premise bound), both written by
 * `pendubot export-header`.
 *
 * Other designs with the same names (prefix cert), chosen at compile time:
 *   -DCERT_GAINS_HEADER='"robust_pendubot.h"'     the robust (box) design's gains (same geometry)
 *   -DCERT_GAINS_HEADER='"robust_delay_pendubot.h"' -DCERT_GEOMETRY_HEADER='"robust_delay_pendubot_geometry.h"'
 *       the robust design with one sample of computation delay (pendubot export-header
 *       --design robust-delay; its own look-ahead d in its geometry header). Its gains act on
 *       xi = (z, u[k-1]) (CERT_NX = 8 + CERT_NU), which selects the delayed step below.
 */
#ifndef PENDUBOT_CERTIFIED_STEP_H
#define PENDUBOT_CERTIFIED_STEP_H

#ifdef CERT_GAINS_HEADER
#include CERT_GAINS_HEADER
#else
#include "cert_pendubot.h"
#endif
#ifdef CERT_GEOMETRY_HEADER
#include CERT_GEOMETRY_HEADER
#else
#include "cert_pendubot_geometry.h"
#endif

/* the design coordinates z: 8; a delayed design's law acts on xi = (z, u[k-1]) */
#define CERT_NZS 8
#if CERT_NX == CERT_NZS + CERT_NU
#define CERT_DELAYED 1
#elif CERT_NX != CERT_NZS
#error "the gains header must act on z (8 states) or on xi = (z, u[k-1]) (8 + CERT_NU states)"
#endif
/* a delayed design's gains need its own geometry header (its look-ahead d), and vice versa */
#if defined(CERT_DELAYED) && !defined(CERT_GEOMETRY_DELAYED)
#error "delayed gains (xi = (z, u[k-1])) need their own geometry: -DCERT_GEOMETRY_HEADER='\"<stem>_geometry.h\"'"
#elif !defined(CERT_DELAYED) && defined(CERT_GEOMETRY_DELAYED)
#error "a delayed design's geometry header needs that design's gains (-DCERT_GAINS_HEADER=...)"
#endif

typedef struct {
    float z[CERT_NZS];         /* design coordinates [e_f, e_l, theta1, theta2, eps_R, eps_L, omega1, omega2] */
    float zeta;                /* premise: heading rate (r/w)(omega_R - omega_L) [rad/s] */
    int in_region;             /* 1 if |zeta| <= CERT_HEADING_RATE_MAX (the certificate holds) */
    float alpha[CERT_NU];      /* wheel accelerations alpha_R, alpha_L [rad/s^2] (feedback + feed-forward)
                                  computed by this step (delayed design: applied from the next step) */
    float omega_ref[CERT_NU];  /* wheel speed references for the PI loops at k + 1 [rad/s], to write now */
} cert_step_result;

#ifndef CERT_DELAYED
/*
 * One control step, every CERT_TS seconds.
 *   x          measured state [x, y, theta1, theta2, omega_R, omega_L, omega1, omega2]
 *   theta3     measured heading [rad] (odometry)
 *   ref        reference robot: [x_ref, y_ref, theta3_ref, heading rate of the reference,
 *              omega_R,ref, omega_L,ref, alpha_R,ref, alpha_L,ref]; all zero except theta3_ref
 *              for regulation ("park at theta3_ref").
 */
void cert_control_step(const float x[CERT_NZS], float theta3, const float ref[8],
                       cert_step_result *out);
#else
/*
 * The delayed design (one sample of computation delay, pendubot.delay_design.DelayedController).
 * The design assumes that the command computed from the sample at k is applied from sample
 * k + 1 (for the whole sample k + 1 .. k + 2), and its law remembers its last feedback command:
 *     u_fb[k] = sum_j h_j(zeta_k) (K_j^z z_k + K_j^u u_fb[k-1]),  alpha[k] = u_fb[k] + alpha_ff[k].
 * So the step at sample k
 *   1. writes omega_ref = omega[k] + Ts alpha[k-1] (Figure 4 with the last step's command; it
 *      needs only this sample's wheel speeds: cert_delayed_speed_ref gives it before the law
 *      runs, for a firmware that writes it to the speed loops at once), then
 *   2. computes alpha[k] and keeps it (and u_fb[k]) in the caller-owned memory for sample k + 1.
 * Before the first step (and after a restart) call cert_step_reset: no command yet (zero),
 * as the design's simulations start (pendubot.delay_design: zero memory).
 */
typedef struct {
    float u_prev[CERT_NU];     /* u_fb[k-1]: the law's memory (the last feedback command) */
    float alpha_prev[CERT_NU]; /* alpha[k-1]: the last step's whole command, applied at this step */
} cert_step_memory;

void cert_step_reset(cert_step_memory *mem);

/* omega[k] + Ts alpha[k-1] for the speed loops (step 1 above; cert_control_step writes the same) */
static inline void cert_delayed_speed_ref(const float x[CERT_NZS], const cert_step_memory *mem,
                                          float omega_ref[CERT_NU])
{
    int i;
    for (i = 0; i < CERT_NU; ++i) {
        omega_ref[i] = x[4 + i] + CERT_TS * mem->alpha_prev[i];
    }
}

/* x, theta3, ref as for the undelayed step; mem: the memory (read and updated) */
void cert_control_step(const float x[CERT_NZS], float theta3, const float ref[8],
                       cert_step_memory *mem, cert_step_result *out);
#endif

#endif /* PENDUBOT_CERTIFIED_STEP_H */
