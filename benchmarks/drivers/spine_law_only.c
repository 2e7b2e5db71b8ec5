/* benchmarks/bench_spine.py: the bare law of the generated core (static there) behind a function
 * of its own, like for like with CasADi's law(). The core's public functions are renamed on the
 * command line (-Dleg_step=bench_copy_leg_step ...) so that this copy links beside the real core.
 *
 * Compiled with, besides the robot macros: -DSMC_SOURCE ("leg.c"), -DHAVE_LAW_ONLY and, when
 * it is 1, -DLAW_CALL: the exact law call of the generated step, without its semicolon. */
#include <math.h>

#include SMC_SOURCE

void bench_law_only(const double y[], const double ref[], const SMC(params_t) *p, double u_raw[], double s[]);

void bench_law_only(const double y[], const double ref[], const SMC(params_t) *p, double u_raw[], double s[])
{
#if HAVE_LAW_ONLY
    LAW_CALL;
#else
    (void)y;
    (void)ref;
    (void)p;
    u_raw[0] = s[0] = NAN;
#endif
}
