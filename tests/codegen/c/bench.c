/*
 * Instruction-count benchmark: calls <prefix>_control (or <prefix>_control_reference with
 * -DBENCH_REFERENCE, or nothing with -DBENCH_EMPTY) N_CALLS times, cycling through the
 * N_VECTORS inputs of vectors.h. QEMU counts the instructions executed by the whole program
 * (-singlestep -d exec,nochain); the cost of one call is
 *     (count(law) - count(BENCH_EMPTY)) / N_CALLS,
 * i.e. everything the law adds, including its prologue and epilogue.
 * Compile with  -include <header.h> -include <vectors.h> -DPFX=<prefix> -DPFXU=<PREFIX>
 * -DN_CALLS=<n>.
 */
#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#if defined(BENCH_EMPTY)
#define CONTROL(x, z, u) ((void)(x), (void)(z), (void)(u))
#elif defined(BENCH_REFERENCE)
#define CONTROL CAT(PFX, _control_reference)
#else
#define CONTROL CAT(PFX, _control)
#endif
#define NU CAT(PFXU, _NU)

volatile float bench_u[NU];

/* noipa: no inlining, cloning or interprocedural shortcuts across the call. */
__attribute__((noipa)) static void step(const float *x, const float *z, float *u)
{
    CONTROL(x, z, u);
}

int main(void)
{
    float u[NU];
    int k, i;
    for (i = 0; i < NU; ++i) {
        u[i] = 0.0f;
    }
    for (k = 0; k < N_CALLS; ++k) {
        step(test_x[k % N_VECTORS], test_z[k % N_VECTORS], u);
        for (i = 0; i < NU; ++i) {
            bench_u[i] = u[i];
        }
    }
    return 0;
}
