/* "The limit" for the nonlinear strut: the benchmark's plain C peer.

   The hydro-pneumatic strut of models/hydropneumatic.py written again from
   its docstring, the obvious way (as models/hydropneumatic_numpy.py does in
   numpy): polytropic gas springs p = p0 (V0 / (V0 - A d))^n, valves
   c v + cq v (sqrt(v^2 + eps^2) - eps), the node law solved for the valve-2
   flow, quadratic end stops and a tire that only pushes, both through the C2
   smooth ramp. Fixed-step RK4, one step per sample, the road linear between
   its samples (u, the n + 1 samples: the stages read it at the start, the
   midpoint and the end of the step); outputs acc, travel, dtl, f_stop;
   criteria per output sum y^2 and
   max |y|, and the samples on a stop (f_stop != 0).

   One design (limit_one) and D designs in lockstep (limit_lockstep, designs
   in the inner loop so that the compiler vectorises across them). The
   benchmark prepends #define D and compiles with the fast path's flags
   (-O3 -march=native -fno-math-errno -ffp-contract=fast) and the C
   library's vector pow (libmvec), declared below.

   Parameters, per design (lockstep: each followed by its D designs,
   prm[NPRM][D]), in the order of the enum; acc: sq[4], max[4], on_stop. */
#include <math.h>

__attribute__((simd("notinbranch"))) double pow(double, double);

enum { MS, MU, KT, C1, CQ1, C2, CQ2, A1, A2, P01, P02, V01, V02, PN, EPS, TC, TR, KS, SS,
       FS, NPRM };
#define G 9.81
#define NACC 9

static inline double ramp(double z, double w)
{
    const double s = (z + w) / (2 * w);
    return z >= w ? z : (z <= -w ? 0.0 : 2 * w * (s * s * s - s * s * s * s / 2));
}

/* state derivative and outputs at x, road height xo; parameter i is q[i * st] */
static inline void strut(const double *x, double xo, const double *q, int st,
                         double *dx, double *y)
{
#define Q(i) q[(i) * st]
    const double xs = x[0], vs = x[1], xu = x[2], vu = x[3], x3 = x[4];
    const double F1 = Q(A1) * Q(P01) * (pow(Q(V01) / (Q(V01) - Q(A1) * (x3 - xs)), Q(PN)) - 1);
    const double F2 = Q(A2) * Q(P02) * (pow(Q(V02) / (Q(V02) - Q(A2) * (xu - x3)), Q(PN)) - 1);
    const double v = vu - vs, eps = Q(EPS);
    const double Fc1 = Q(C1) * v + Q(CQ1) * v * (sqrt(v * v + eps * eps) - eps);
    const double Fc2 = F1 - F2, fe = Q(C2) * eps;
    const double w = 2 * Fc2 / (Q(C2) + sqrt(Q(C2) * Q(C2)
                                             + 4 * Q(CQ2) * (sqrt(Fc2 * Fc2 + fe * fe) - fe)));
    const double e = xs - xu;
    const double pc = ramp(Q(TC) - e, Q(SS)), pr = ramp(e - Q(TR), Q(SS));
    const double Fs = Q(KS) * (pc * pc - pr * pr);
    const double L = (Q(MS) + Q(MU)) * G;
    const double Ft = ramp(Q(KT) * (xo - xu) + L, Q(FS));
    const double F = F1 + Fc1 + Fs;              /* dynamic part: the weights balance */
    dx[0] = vs;
    dx[1] = F / Q(MS);
    dx[2] = vu;
    dx[3] = (Ft - L - F) / Q(MU);
    dx[4] = vu - w;
    y[0] = dx[1];
    y[1] = xu - xs;
    y[2] = Ft - L;
    y[3] = Fs;
#undef Q
}

static inline void accumulate(const double *y, double *a, int st)
{
    for (int j = 0; j < 4; ++j) {
        const double m = fabs(y[j]);
        a[j * st] += y[j] * y[j];
        a[(4 + j) * st] = m > a[(4 + j) * st] ? m : a[(4 + j) * st];
    }
    a[8 * st] += y[3] != 0.0 ? 1.0 : 0.0;
}

static inline void rk4(double *x, double xo, double xo1, const double *q, int st, double h,
                       double *y)
{
    double k1[5], k2[5], k3[5], k4[5], t[5], yy[4];
    const double xm = xo + 0.5 * (xo1 - xo);
    strut(x, xo, q, st, k1, y);
    for (int i = 0; i < 5; ++i) t[i] = x[i] + h / 2 * k1[i];
    strut(t, xm, q, st, k2, yy);
    for (int i = 0; i < 5; ++i) t[i] = x[i] + h / 2 * k2[i];
    strut(t, xm, q, st, k3, yy);
    for (int i = 0; i < 5; ++i) t[i] = x[i] + h * k3[i];
    strut(t, xo1, q, st, k4, yy);
    for (int i = 0; i < 5; ++i) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

void limit_one(int n, double h, const double *restrict u, const double *restrict prm,
               double *restrict acc)
{
    double x[5] = {0}, y[4];
    for (int j = 0; j < NACC; ++j) acc[j] = 0;
    for (int k = 0; k < n; ++k) {
        rk4(x, u[k], u[k + 1], prm, 1, h, y);
        accumulate(y, acc, 1);
    }
}

void limit_lockstep(int n, double h, const double *restrict u, const double *restrict prm,
                    double *restrict acc)
{
    static double x[5][D], a[NACC][D];
    for (int i = 0; i < 5; ++i) for (int d = 0; d < D; ++d) x[i][d] = 0;
    for (int j = 0; j < NACC; ++j) for (int d = 0; d < D; ++d) a[j][d] = 0;
    for (int k = 0; k < n; ++k) {
        const double xo = u[k], xo1 = u[k + 1];
        for (int d = 0; d < D; ++d) {
            double xd[5], y[4];
            for (int i = 0; i < 5; ++i) xd[i] = x[i][d];
            rk4(xd, xo, xo1, prm + d, D, h, y);
            for (int i = 0; i < 5; ++i) x[i][d] = xd[i];
            accumulate(y, &a[0][d], D);
        }
    }
    for (int j = 0; j < NACC; ++j) for (int d = 0; d < D; ++d) acc[j * D + d] = a[j][d];
}
