/* Special functions and log-space helpers, in double whatever hdp_real is. */
#include "internal.h"

/* psi(x) for x > 0: shift up to x >= 10 with psi(x) = psi(x + 1) - 1/x, then
 * the asymptotic series (error below 1e-16 there). */
double hdpi_digamma(double x)
{
    double shift = 0.0;
    while (x < 10.0) {
        shift -= 1.0 / x;
        x += 1.0;
    }
    const double r = 1.0 / x, r2 = r * r;
    const double series =
        r2 * (1.0 / 12 - r2 * (1.0 / 120 - r2 * (1.0 / 252 - r2 * (1.0 / 240 - r2 * (1.0 / 132 - r2 * (691.0 / 32760 - r2 / 12))))));
    return shift + log(x) - 0.5 * r - series;
}

/* log Gamma(x) for x > 0: shift up to x >= 10, then Stirling's series. */
double hdpi_lgamma(double x)
{
    double prod = 1.0;
    while (x < 10.0) {
        prod *= x;
        x += 1.0;
    }
    const double r = 1.0 / x, r2 = r * r;
    const double series =
        r * (1.0 / 12 - r2 * (1.0 / 360 - r2 * (1.0 / 1260 - r2 * (1.0 / 1680 - r2 * (1.0 / 1188 - r2 * (691.0 / 360360 - r2 / 156))))));
    const double half_log_2pi = 0.91893853320467274178;
    return (x - 0.5) * log(x) - x + half_log_2pi + series - log(prod);
}

double hdpi_logsumexp(const hdp_real *x, uint32_t n)
{
    double top = -INFINITY;
    for (uint32_t i = 0; i < n; i++)
        if (x[i] > top)
            top = x[i];
    if (!isfinite(top))
        return top;
    double sum = 0.0;
    for (uint32_t i = 0; i < n; i++)
        sum += hdpi_exp(x[i] - top);
    return top + log(sum);
}

hdp_real hdpi_log_normalize(hdp_real *x, uint32_t n, hdp_real *p)
{
    double top = -INFINITY;
    for (uint32_t i = 0; i < n; i++)
        if (x[i] > top)
            top = x[i];
    double sum = 0.0;
    for (uint32_t i = 0; i < n; i++) {
        const double e = isfinite(top) ? hdpi_exp(x[i] - top) : NAN;
        p[i] = (hdp_real)e;
        sum += e;
    }
    const hdp_real norm = (hdp_real)(top + log(sum));
    const double inv = 1.0 / sum;
    for (uint32_t i = 0; i < n; i++) {
        x[i] -= norm;
        p[i] = (hdp_real)(p[i] * inv);
    }
    return norm;
}

void hdpi_expect_log_sticks(const hdp_real *p, const hdp_real *q, uint32_t n, hdp_real *elog)
{
    double tail = 0.0; /* sum_{l<i} E[log(1 - W_l)] */
    for (uint32_t i = 0; i + 1 < n; i++) {
        const double dig_sum = hdpi_digamma(p[i] + q[i]);
        elog[i] = (hdp_real)(hdpi_digamma(p[i]) - dig_sum + tail);
        tail += hdpi_digamma(q[i]) - dig_sum;
    }
    elog[n - 1] = (hdp_real)tail;
}
