/* benchmarks/bench_fmu.py: the controller FMU's binary, loaded with dlopen and called through its
 * FMI 3 functions (set y and ref, fmi3DoStep over one T_s, get u), beside the bare SMC(step)
 * compiled from the same sources with the same flags, interleaved rounds (timing.h) in one process.
 *
 * Usage: fmu_step LIBRARY TOKEN [REPS [ROUNDS]]; prints one line per round: "bare_ns fmu_ns".
 * The value references come from the FMU's modelDescription.xml as -DVR_Y=.. -DVR_REF=.. -DVR_U=..
 * (the first of each block) and -DSAMPLE_TIME=..; the robot's API as SMC(x), SMC_M(x), SMC_HEADER. */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi3Functions.h"
#include "timing.h"
#include SMC_HEADER

typedef SMC(real_t) real;
#define POOL 1024
#define NY SMC_M(NY)
#define NREF SMC_M(NREF)
#define NU SMC_M(N)

static real ys[POOL][NY], refs[POOL][NREF];
static double ysd[POOL][NY], refsd[POOL][NREF];
static fmi3ValueReference vr_y[NY], vr_ref[NREF], vr_u[NU];
static SMC(ctl_t) bare;
static real u_bare[NU];
static double u_fmu[NU];
static double probe;
static fmi3Instance inst;
static double t_now;
static fmi3SetFloat64TYPE *set_f64;
static fmi3GetFloat64TYPE *get_f64;
static fmi3DoStepTYPE *do_step;

static double uniform(unsigned long long *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) / 9007199254740992.0;
}

static void call(int f, int i)
{
    if (f == 0) {
        SMC(step)(&bare, ys[i], refs[i], u_bare);
        probe = (double)u_bare[0];
    } else {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        set_f64(inst, vr_y, NY, ysd[i], NY);
        set_f64(inst, vr_ref, NREF, refsd[i], NREF);
        do_step(inst, t_now, SAMPLE_TIME, fmi3True, &event, &terminate, &early, &last);
        t_now += SAMPLE_TIME;
        get_f64(inst, vr_u, NU, u_fmu, NU);
        probe = u_fmu[0];
    }
}

static void *symbol(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (f == NULL) {
        fprintf(stderr, "no %s in the FMU binary\n", name);
        exit(1);
    }
    return f;
}

int main(int argc, char **argv)
{
    int reps = argc > 3 ? atoi(argv[3]) : 200000, rounds = argc > 4 ? atoi(argv[4]) : 15, k, i;
    unsigned long long s = 88172645463325252ULL;
    double *t;
    void *lib;
    fmi3InstantiateCoSimulationTYPE *instantiate;
    if (argc < 3) {
        fprintf(stderr, "usage: fmu_step LIBRARY TOKEN [REPS [ROUNDS]]\n");
        return 2;
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "%s\n", dlerror());
        return 1;
    }
    *(void **)(&instantiate) = symbol(lib, "fmi3InstantiateCoSimulation");
    *(void **)(&set_f64) = symbol(lib, "fmi3SetFloat64");
    *(void **)(&get_f64) = symbol(lib, "fmi3GetFloat64");
    *(void **)(&do_step) = symbol(lib, "fmi3DoStep");
    for (k = 0; k < POOL; ++k) {
        for (i = 0; i < NY; ++i) ysd[k][i] = 0.4 * uniform(&s) - 0.2, ys[k][i] = (real)ysd[k][i];
        for (i = 0; i < NREF; ++i) refsd[k][i] = 0.4 * uniform(&s) - 0.2, refs[k][i] = (real)refsd[k][i];
    }
    for (i = 0; i < NY; ++i) vr_y[i] = (fmi3ValueReference)(VR_Y + i);
    for (i = 0; i < NREF; ++i) vr_ref[i] = (fmi3ValueReference)(VR_REF + i);
    for (i = 0; i < NU; ++i) vr_u[i] = (fmi3ValueReference)(VR_U + i);
    inst = instantiate("bench", argv[2], "", fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, NULL, NULL);
    if (inst == NULL) {
        fprintf(stderr, "fmi3InstantiateCoSimulation failed\n");
        return 1;
    }
    ((fmi3EnterInitializationModeTYPE *)symbol(lib, "fmi3EnterInitializationMode"))(inst, fmi3False, 0.0, 0.0,
                                                                                    fmi3False, 0.0);
    ((fmi3ExitInitializationModeTYPE *)symbol(lib, "fmi3ExitInitializationMode"))(inst);
    SMC(init)(&bare);
    t = malloc(sizeof(double) * 2 * (size_t)rounds);
    time_interleaved(2, reps, rounds, POOL, call, &probe, t);
    for (k = 0; k < rounds; ++k) printf("%.3f %.3f\n", t[k], t[rounds + k]);
    ((fmi3FreeInstanceTYPE *)symbol(lib, "fmi3FreeInstance"))(inst);
    free(t);
    return 0;
}
