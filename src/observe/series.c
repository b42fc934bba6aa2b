/* Statistics of time series: what a report computes from the samples of a run. */
#include <granite/granite.h>

#include <math.h>

double gr_observe_mean(const double *x, int a, int b)
{
    double m = 0;
    for (int k = a; k < b; k++)
        m += x[k];
    return b > a ? m / (b - a) : NAN;
}
