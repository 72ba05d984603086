/* "The limit": the benchmark's plain C peer of the linear fast path.

   The same recursion and criteria, written the obvious way with dense
   matrices: x+ = Phi x + Gamma u, every output y = C x + D u, and per output
   sum w y^2, sum w y, max w |y|, plus the lift-off count of output IDTL.
   One design (limit_one) and D designs in lockstep (limit_lockstep, designs
   in the inner loop so the compiler vectorises across them). The benchmark
   prepends #define NX, NU, NY, D and compiles with -O3 -march=native
   -ffp-contract=fast (multiply-adds fused where the compiler likes).

   Layouts (row-major): Phi[NX][NX], Gam[NX][NU], C[NY][NX], Dm[NY][NU];
   lockstep: every entry followed by its D designs, e.g. Phi[NX][NX][D].
   acc: sq[NY], sum[NY], max[NY], lift (then [.][D] for lockstep). */
#include <math.h>

void limit_one(int n, const double *restrict Phi, const double *restrict Gam,
               const double *restrict C, const double *restrict Dm,
               const double *restrict u, const double *restrict w, double load,
               int idtl, double *restrict acc)
{
    double x[NX] = {0}, xn[NX], y[NY];
    double sq[NY] = {0}, sm[NY] = {0}, mx[NY] = {0}, lift = 0;
    for (int k = 0; k < n; ++k) {
        const double *uk = u + (long)k * NU, wk = w[k];
        for (int j = 0; j < NY; ++j) {
            double s = 0;
            for (int i = 0; i < NX; ++i) s += C[j * NX + i] * x[i];
            for (int i = 0; i < NU; ++i) s += Dm[j * NU + i] * uk[i];
            y[j] = s;
        }
        for (int j = 0; j < NY; ++j) {
            const double t = fabs(y[j]) * wk;
            sq[j] += wk * y[j] * y[j];
            sm[j] += wk * y[j];
            mx[j] = t > mx[j] ? t : mx[j];
        }
        lift += y[idtl] < -load ? wk : 0.0;
        for (int i = 0; i < NX; ++i) {
            double s = 0;
            for (int l = 0; l < NX; ++l) s += Phi[i * NX + l] * x[l];
            for (int l = 0; l < NU; ++l) s += Gam[i * NU + l] * uk[l];
            xn[i] = s;
        }
        for (int i = 0; i < NX; ++i) x[i] = xn[i];
    }
    for (int j = 0; j < NY; ++j) {
        acc[j] = sq[j];
        acc[NY + j] = sm[j];
        acc[2 * NY + j] = mx[j];
    }
    acc[3 * NY] = lift;
}

void limit_lockstep(int n, const double *restrict Phi, const double *restrict Gam,
                    const double *restrict C, const double *restrict Dm,
                    const double *restrict u, const double *restrict w,
                    const double *restrict load, int idtl, double *restrict acc)
{
    static double x[NX][D], xn[NX][D], y[NY][D];
    double (*a)[D] = (double (*)[D])acc;          /* a[3 NY + 1][D] */
    for (int i = 0; i < NX; ++i) for (int d = 0; d < D; ++d) x[i][d] = 0;
    for (int j = 0; j < 3 * NY + 1; ++j) for (int d = 0; d < D; ++d) a[j][d] = 0;
    for (int k = 0; k < n; ++k) {
        const double *uk = u + (long)k * NU, wk = w[k];
        for (int j = 0; j < NY; ++j) {
            for (int d = 0; d < D; ++d) y[j][d] = 0;
            for (int i = 0; i < NX; ++i)
                for (int d = 0; d < D; ++d) y[j][d] += C[(j * NX + i) * D + d] * x[i][d];
            for (int i = 0; i < NU; ++i)
                for (int d = 0; d < D; ++d) y[j][d] += Dm[(j * NU + i) * D + d] * uk[i];
        }
        for (int j = 0; j < NY; ++j)
            for (int d = 0; d < D; ++d) {
                const double t = fabs(y[j][d]) * wk;
                a[j][d] += wk * y[j][d] * y[j][d];
                a[NY + j][d] += wk * y[j][d];
                a[2 * NY + j][d] = t > a[2 * NY + j][d] ? t : a[2 * NY + j][d];
            }
        for (int d = 0; d < D; ++d) a[3 * NY][d] += y[idtl][d] < -load[d] ? wk : 0.0;
        for (int i = 0; i < NX; ++i) {
            for (int d = 0; d < D; ++d) xn[i][d] = 0;
            for (int l = 0; l < NX; ++l)
                for (int d = 0; d < D; ++d) xn[i][d] += Phi[(i * NX + l) * D + d] * x[l][d];
            for (int l = 0; l < NU; ++l)
                for (int d = 0; d < D; ++d) xn[i][d] += Gam[(i * NU + l) * D + d] * uk[l];
        }
        for (int i = 0; i < NX; ++i) for (int d = 0; d < D; ++d) x[i][d] = xn[i][d];
    }
}
