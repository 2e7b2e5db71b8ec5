/* Driver of tests/test_c_trig.py, included after the sincos kernel `trig_kernel` (templates/trig.j2).
 * trig_run: the kernel over n angles (n a multiple of 4). trig_ulp: the error of given sin, cos
 * values in ulp of the true result, long double sinl and cosl being the truth (64-bit
 * significands on x86: their own error is about 2^-11 ulp of a double), and libm's. */
#include <float.h>

void trig_run(const double *x, double *s, double *c, int n)
{
    trig_kernel(x, s, c, n);
}

static double ulps(double got, long double want)
{
    /* the ulp of a double of want's binade (the smallest subnormal step below DBL_MIN) */
    int e = (want == 0.0L) ? DBL_MIN_EXP : ilogb((double)want);
    double ulp = ldexp(1.0, (e < DBL_MIN_EXP - 1 ? DBL_MIN_EXP - 1 : e) - (DBL_MANT_DIG - 1));
    return (double)(fabsl((long double)got - want) / (long double)ulp);
}

int trig_truth_digits(void)
{
    return LDBL_MANT_DIG;
}

/* err[4 i ...]: kernel sin, kernel cos, libm sin, libm cos errors at x[i]. */
void trig_ulp(const double *x, const double *s, const double *c, double *err, long n)
{
    long i;
    for (i = 0; i < n; ++i) {
        long double ts = sinl((long double)x[i]), tc = cosl((long double)x[i]);
        err[4 * i] = ulps(s[i], ts);
        err[4 * i + 1] = ulps(c[i], tc);
        err[4 * i + 2] = ulps(sin(x[i]), ts);
        err[4 * i + 3] = ulps(cos(x[i]), tc);
    }
}
