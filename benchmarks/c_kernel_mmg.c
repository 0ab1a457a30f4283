/* Reference for benchmarks/bench_simulate.py (not part of pmmkit): the MMG right-hand side
 * of pmmkit.models.mmg._batch_forces and the classical RK4 of pmmkit.simulation, vectorised
 * over batch members (each stage one loop over members, no branch in it), built by the
 * benchmark with gcc -O3 -march=native -ffast-math -fopenmp-simd (glibc's vector sin, cos,
 * exp, atan2: libmvec).
 * It runs B identical KVLCC2 turning circles with a rate-limited rudder to 35 deg and stops
 * when every member has turned 540 deg; it prints the CPU seconds of the integration and the
 * tactical diameter / L (linear between samples: a check that it is the same turn).
 *
 * argv: B L U0 dt rudder_rate, then the 29 parameter products of pmmkit.simulation._compiled
 * MMG_KEYS, the inverse mass matrix (i11 i22 i23 i32 i33) and the 16 hull coefficients
 * Xvv Xvr Xrr Xvvvv Yv Yr Yvvv Yvvr Yvrr Yrrr Nv Nr Nvvv Nvvr Nvrr Nrrr. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

enum { xP, lR, C1n, C2p, C2m, wP, nD, k0, k1, k2, kap, eta, eps, cT, gm, gp, cF, fa, R0, tP,
       tR, aH, xR, my, mx, xGm, xGmn, q0, LL, NP };

static double P[NP], inv[5], H[16];

static void rates(int n, const double *restrict u, const double *restrict v,
                  const double *restrict r, const double *restrict psi, double d,
                  double *restrict du, double *restrict dv, double *restrict dr,
                  double *restrict dx, double *restrict dy, double *restrict dp)
{
    const double sd = sin(d), cd = cos(d);
    double p[NP], iv[5], h[16];  /* local copies: no aliasing with the outputs */
    for (int k = 0; k < NP; k++) p[k] = P[k];
    for (int k = 0; k < 5; k++) iv[k] = inv[k];
    for (int k = 0; k < 16; k++) h[k] = H[k];
    /* cos and sin of the heading in loops of their own: together gcc makes them one sincos,
       which has no vector version */
    for (int i = 0; i < n; i++) dx[i] = cos(psi[i]);
    for (int i = 0; i < n; i++) dy[i] = sin(psi[i]);
#pragma omp simd
    for (int i = 0; i < n; i++) {
        double U2 = u[i] * u[i] + v[i] * v[i], U = sqrt(U2);
        double vp = v[i] / U, rp = r[i] * p[LL] / U, beta = atan2(-v[i], u[i]);
        double v2 = vp * vp, r2 = rp * rp;
        double Xh = h[0] * v2 + h[1] * vp * rp + h[2] * r2 + h[3] * v2 * v2;
        double Yh = h[4] * vp + h[5] * rp + h[6] * v2 * vp + h[7] * v2 * rp + h[8] * vp * r2
                    + h[9] * r2 * rp;
        double Nh = h[10] * vp + h[11] * rp + h[12] * v2 * vp + h[13] * v2 * rp
                    + h[14] * vp * r2 + h[15] * r2 * rp;
        double bP = beta - p[xP] * rp;
        double w = (1.0 - exp(fabs(bP) * p[C1n])) * (bP > 0 ? p[C2p] : p[C2m]) + 1.0;
        w *= p[wP];
        double J = u[i] * w / p[nD];
        double KT = (p[k2] * J + p[k1]) * J + p[k0];
        double race = (sqrt(8.0 * KT / (M_PI * J * J) + 1.0) - 1.0) * p[kap] + 1.0;
        double uR = p[eps] * u[i] * w * sqrt(p[eta] * race * race + 1.0 - p[eta]);
        double bR = beta - p[lR] * rp;
        double vR = U * (bR < 0 ? p[gm] : p[gp]) * bR;
        double FN = (uR * uR + vR * vR) * p[cF] * p[fa] * sin(d - atan2(vR, uR));
        double q = p[q0] * U2;
        double X = (Xh - p[R0]) * q + KT * p[cT] * p[tP] + p[tR] * FN * sd
                   + p[my] * v[i] * r[i] + p[xGm] * r[i] * r[i];
        double Y = Yh * q + p[aH] * FN * cd + p[mx] * u[i] * r[i];
        double N = Nh * q * p[LL] + p[xR] * FN * cd + p[xGmn] * u[i] * r[i];
        du[i] = X * iv[0];
        dv[i] = iv[1] * Y + iv[2] * N;
        dr[i] = iv[3] * Y + iv[4] * N;
        double c = dx[i], s = dy[i];
        dx[i] = u[i] * c - v[i] * s;
        dy[i] = u[i] * s + v[i] * c;
        dp[i] = r[i];
    }
}

static double *S[6], *K[4][6], *T[6];
static double delta_max, rate;

static double angle(double t) { double a = rate * t; return a < delta_max ? a : delta_max; }

static void rk4(int n, double t0, double h)
{
    const double hh = 0.5 * h, w[4] = {0.0, hh, hh, h};
    const double d[4] = {angle(t0), angle(t0 + hh), angle(t0 + hh), angle(t0 + h)};
    for (int k = 0; k < 4; k++) {
        double **src = S;
        if (k) {
            for (int j = 0; j < 6; j++)
                for (int i = 0; i < n; i++) T[j][i] = S[j][i] + w[k] * K[k - 1][j][i];
            src = T;
        }
        rates(n, src[0], src[1], src[2], src[5], d[k], K[k][0], K[k][1], K[k][2], K[k][3],
              K[k][4], K[k][5]);
    }
    const double h6 = h / 6.0;
    for (int j = 0; j < 6; j++)
        for (int i = 0; i < n; i++)
            S[j][i] += h6 * ((K[1][j][i] + K[2][j][i]) * 2.0 + K[0][j][i] + K[3][j][i]);
}

int main(int argc, char **argv)
{
    if (argc != 6 + NP + 5 + 16) {
        fprintf(stderr, "usage: see the comment at the top\n");
        return 2;
    }
    int n = atoi(argv[1]);
    double L = atof(argv[2]), U0 = atof(argv[3]), dt = atof(argv[4]);
    rate = atof(argv[5]);
    for (int k = 0; k < NP; k++) P[k] = atof(argv[6 + k]);
    for (int k = 0; k < 5; k++) inv[k] = atof(argv[6 + NP + k]);
    for (int k = 0; k < 16; k++) H[k] = atof(argv[11 + NP + k]);
    delta_max = 35.0 * M_PI / 180.0;
    for (int j = 0; j < 6; j++) {
        S[j] = calloc(n, sizeof(double));
        T[j] = calloc(n, sizeof(double));
        for (int k = 0; k < 4; k++) K[k][j] = calloc(n, sizeof(double));
    }
    for (int i = 0; i < n; i++) S[0][i] = U0;
    const double t_kink = delta_max / rate;
    double t = 0.0, y180 = 0.0, psi_prev = 0.0, y_prev = 0.0;
    int got180 = 0;  /* (not isnan: -ffast-math assumes no NaN) */
    clock_t c0 = clock();
    for (int step = 0; step < 100000; step++) {
        double t1 = (step + 1) * dt;
        if (t_kink > t + 1e-9 * dt && t_kink < t1 - 1e-9 * dt) {
            rk4(n, t, t_kink - t);
            rk4(n, t_kink, t1 - t_kink);
        } else {
            rk4(n, t, dt);
        }
        t = t1;
        if (!got180 && S[5][0] >= M_PI) {
            y180 = y_prev + (M_PI - psi_prev) / (S[5][0] - psi_prev) * (S[4][0] - y_prev);
            got180 = 1;
        }
        psi_prev = S[5][0];
        y_prev = S[4][0];
        int done = 1;
        for (int i = 0; i < n; i++) done &= S[5][i] >= 3.0 * M_PI;
        if (done) break;
    }
    double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
    printf("%.6f %.6f\n", cpu, fabs(y180) / L);
    return 0;
}
