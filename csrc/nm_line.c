/* Line elements: a path from an origin through frictionless sliding points
 * to an insertion, each point fixed on a body. The tension is uniform along
 * the path: T = dynfac * curve(L - L_rest) + c dL/dt (clipped at zero for
 * tension-only elements), with L the summed segment lengths. Point k is
 * pulled by T (u_k - u_{k-1}) with u_k the unit vector of segment k, so the
 * element takes exactly the power T dL/dt from the bodies.
 */
#include <math.h>
#include <string.h>

#include "nm_core.h"
#include "nm_internal.h"
#include "nm_math.h"

/* Output fields: length, elongation, lengthening rate, tension, strain,
 * strain rate, activation, active (contractile) force, passive force. */
enum { LO_LEN = 0, LO_ELONG = 1, LO_RATE = 2, LO_T = 3, LO_EPS = 4, LO_EPSRATE = 5, LO_ACT = 6, LO_FCE = 7,
       LO_FPE = 8 };

/* Activation dynamics (thesis eqs. 2.17-2.18), dE/dt = (u - E) / T_e,
 * dA/dt = (E - A) / T_a, for a neural input stepping from u0 to u1 at t_on
 * with E = A = u0 before it. E moves monotonically toward u1 and A lags
 * behind it, so E - A keeps the sign of u1 - u0 and T_a is T_ac (rising)
 * or T_da (falling) throughout: the response is that of two first-order
 * lags in series, in closed form. A is continuous with its slope at t_on. */
double nm_muscle_activation(const nm_model *m, const nm_data *d, int e, double t) {
  const double *p = m->line_muscle + NM_MUSCLE_NPARAM * e, *u = d->excitation + 3 * e;
  double u0 = u[0], u1 = u[1], s = t - u[2];
  if (s <= 0 || u1 == u0) return u0;
  double Te = p[NM_MUS_TE], Ta = u1 > u0 ? p[NM_MUS_TAC] : p[NM_MUS_TDA], lag;
  if (fabs(Te - Ta) > 1e-9 * (Te + Ta)) /* (Te e^(-s/Te) - Ta e^(-s/Ta)) / (Te - Ta) */
    lag = (Te * exp(-s / Te) - Ta * exp(-s / Ta)) / (Te - Ta);
  else /* equal time constants: the limit (1 + s/T) e^(-s/T) */
    lag = (1.0 + s / Te) * exp(-s / Te);
  return u1 + (u0 - u1) * lag;
}

/* nm_muscle_activation at d->t, reusing the last result when the neural
 * input and time constants are those of the previous muscle asked for */
static double muscle_activation_memo(const nm_model *m, nm_data *d, int e) {
  const double *p = m->line_muscle + NM_MUSCLE_NPARAM * e, *u = d->excitation + 3 * e;
  double key[6] = {u[0], u[1], u[2], p[NM_MUS_TE], u[1] > u[0] ? p[NM_MUS_TAC] : p[NM_MUS_TDA], d->t};
  double *memo = d->act_memo;
  if (memcmp(key, memo, sizeof key) == 0) return memo[6];
  memcpy(memo, key, sizeof key);
  memo[6] = nm_muscle_activation(m, d, e, d->t);
  return memo[6];
}

/* Hill-type muscle (thesis eqs. 2.6-2.16): passive F_PE = sigma(eps) PCSA
 * with sigma = k eps / (1 - eps / a) for eps = (l - l_free) / l_free > 0,
 * continued linearly past eps = 0.95 a (the formula's pole); active
 * F_CE = A F_max f_H(v / V_max) f_L(l / l_ref), A from the neural input. */
static double muscle_tension(const nm_model *m, nm_data *d, int e, double len, double rate, double *out) {
  const double *p = m->line_muscle + NM_MUSCLE_NPARAM * e;
  double rest = m->line_rest[e];
  double l_free = rest * p[NM_MUS_SFREE] / p[NM_MUS_SREST], l_ref = rest * p[NM_MUS_SREF] / p[NM_MUS_SREST];
  /* passive */
  double eps = (len - l_free) / l_free, a = p[NM_MUS_PE_A], k = p[NM_MUS_PE_K], sigma = 0.0;
  if (eps > 0) {
    double e0 = 0.95 * a;
    if (eps < e0) {
      sigma = k * eps / (1.0 - eps / a);
    } else { /* tangent continuation past 95 % of the asymptote */
      double s0 = k * e0 / (1.0 - e0 / a), ds = k / ((1.0 - e0 / a) * (1.0 - e0 / a));
      sigma = s0 + ds * (eps - e0);
    }
  }
  double F_pe = sigma * p[NM_MUS_PCSA];
  double A = muscle_activation_memo(m, d, e), F_ce = 0.0;
  if (A != 0) { /* active: force-length Gaussian and force-velocity (v > 0 lengthening) */
    double lr = len / l_ref, vr = rate / (p[NM_MUS_VMAX] * l_ref), x = (lr - 1.0) / p[NM_MUS_SK];
    double fL = exp(-x * x), fH;
    if (vr <= -1.0) fH = 0.0;
    else if (vr <= 0.0) fH = (1.0 + vr) / (1.0 - vr / p[NM_MUS_CESH]);
    else fH = (1.0 + vr * p[NM_MUS_CEML] / p[NM_MUS_CESHL]) / (1.0 + vr / p[NM_MUS_CESHL]);
    F_ce = A * p[NM_MUS_STRESS] * p[NM_MUS_PCSA] * fH * fL;
  }
  out[LO_ACT] = A;
  out[LO_FCE] = F_ce;
  out[LO_FPE] = F_pe;
  return F_ce + F_pe;
}

/* Tension of the ligament law (thesis eq. 2.5) at strain eps, rate epsdot. */
static double ligament_tension(const nm_model *m, int e, double eps, double epsdot) {
  int c = m->line_curve[e];
  if (eps < 0 || c < 0) return 0.0; /* slack */
  double elastic = m->line_dynfac[e] * nm_curve_eval(m, c, eps);
  return epsdot > 0 ? elastic * (1.0 + m->line_ratecoef[e] * epsdot) : elastic;
}

/* Tension of line e at length len and lengthening rate `rate`; fills the
 * activation and the active and passive forces of muscles into out. */
static double line_tension(const nm_model *m, nm_data *d, int e, double len, double rate, double *out) {
  int c = m->line_curve[e];
  double rest = m->line_rest[e], elong = len - rest, T;
  out[LO_ACT] = out[LO_FCE] = 0.0;
  if (m->line_law[e] == NM_LINE_LIGAMENT) /* slack below zero strain, dampers included */
    T = elong < 0 ? 0.0 : ligament_tension(m, e, elong / rest, rate / rest) + m->line_damping[e] * rate;
  else if (m->line_law[e] == NM_LINE_MUSCLE)
    T = muscle_tension(m, d, e, len, rate, out) + m->line_damping[e] * rate;
  else
    T = (c >= 0 ? m->line_dynfac[e] * nm_curve_eval(m, c, elong) : 0.0) + m->line_damping[e] * rate;
  if (m->line_tension_only[e] && T < 0) T = 0;
  return T;
}

/* Slots [s0, s1) of one body: arm r = R a, position o + r, velocity
 * v + w x r, force zero; as separate restrict arrays so that the compiler
 * vectorizes the loop. */
static void body_points(int s0, int s1, const double *pose, const double *restrict lx, const double *restrict ly,
                        const double *restrict lz, double *restrict rx, double *restrict ry, double *restrict rz,
                        double *restrict px, double *restrict py, double *restrict pz, double *restrict vx,
                        double *restrict vy, double *restrict vz, double *restrict fx, double *restrict fy,
                        double *restrict fz) {
  double R0 = pose[0], R1 = pose[1], R2 = pose[2], R3 = pose[3], R4 = pose[4], R5 = pose[5], R6 = pose[6];
  double R7 = pose[7], R8 = pose[8], o0 = pose[9], o1 = pose[10], o2 = pose[11];
  double v0 = pose[12], v1 = pose[13], v2 = pose[14], w0 = pose[15], w1 = pose[16], w2 = pose[17];
  for (int s = s0; s < s1; s++) {
    double r0 = R0 * lx[s] + R1 * ly[s] + R2 * lz[s];
    double r1 = R3 * lx[s] + R4 * ly[s] + R5 * lz[s];
    double r2 = R6 * lx[s] + R7 * ly[s] + R8 * lz[s];
    rx[s] = r0, ry[s] = r1, rz[s] = r2;
    px[s] = o0 + r0, py[s] = o1 + r1, pz[s] = o2 + r2;
    vx[s] = v0 + (w1 * r2 - w2 * r1), vy[s] = v1 + (w2 * r0 - w0 * r2), vz[s] = v2 + (w0 * r1 - w1 * r0);
    fx[s] = 0, fy[s] = 0, fz[s] = 0;
  }
}

/* World arms, positions and velocities of all path points, body by body
 * (each body's points are contiguous slots); the point forces start at
 * zero. */
static void path_kinematics(const nm_model *m, nm_data *d) {
  int n = m->size.nlinepoint;
  const double *l = m->linept_local;
  double *r = d->linept_arm, *x = d->linept_x, *v = d->linept_v, *f = d->linept_f;
  for (int b = 0; b < m->size.nbody; b++) {
    int s0 = m->body_linept[b], s1 = m->body_linept[b + 1];
    if (s0 == s1) continue;
    double pose[18];
    memcpy(pose, d->xmat + 9 * b, 9 * sizeof(double));
    memcpy(pose + 9, d->xpos + 3 * b, 3 * sizeof(double));
    memcpy(pose + 12, d->xvel + 3 * b, 3 * sizeof(double));
    memcpy(pose + 15, d->xangvel + 3 * b, 3 * sizeof(double));
    body_points(s0, s1, pose, l, l + n, l + 2 * n, r, r + n, r + 2 * n, x, x + n, x + 2 * n, v, v + n, v + 2 * n, f,
                f + n, f + 2 * n);
  }
}

/* Length, lengthening rate and segment directions (linept_dir) of line e;
 * returns the length. */
static double path_length(const nm_model *m, nm_data *d, int e, double *rate_out) {
  int adr = m->line_adr[e], np = m->line_npoint[e], n = m->size.nlinepoint;
  const int *slot = m->linept_slot + adr;
  const double *px = d->linept_x, *py = px + n, *pz = py + n;
  const double *vx = d->linept_v, *vy = vx + n, *vz = vy + n;
  double *dir = d->linept_dir + 3 * adr;
  double len = 0, rate = 0;
  for (int k = 0; k + 1 < np; k++) {
    int i = slot[k], j = slot[k + 1];
    double u0 = px[j] - px[i], u1 = py[j] - py[i], u2 = pz[j] - pz[i];
    double l = sqrt(u0 * u0 + u1 * u1 + u2 * u2), inv = l > 1e-12 ? 1.0 / l : 0.0; /* degenerate: no direction */
    u0 *= inv, u1 *= inv, u2 *= inv;
    len += l;
    rate += u0 * (vx[j] - vx[i]) + u1 * (vy[j] - vy[i]) + u2 * (vz[j] - vz[i]);
    dir[3 * k] = u0, dir[3 * k + 1] = u1, dir[3 * k + 2] = u2;
  }
  *rate_out = rate;
  return len;
}

/* Tension T along each segment of line e: pulls its first point along
 * the segment and its second point back (point k gets T (u_k - u_{k-1})). */
static void path_loads(const nm_model *m, nm_data *d, int e, double T) {
  int adr = m->line_adr[e], np = m->line_npoint[e], n = m->size.nlinepoint;
  const int *slot = m->linept_slot + adr;
  const double *dir = d->linept_dir + 3 * adr;
  double *fx = d->linept_f, *fy = fx + n, *fz = fy + n;
  for (int k = 0; k + 1 < np; k++) {
    int i = slot[k], j = slot[k + 1];
    double f0 = T * dir[3 * k], f1 = T * dir[3 * k + 1], f2 = T * dir[3 * k + 2];
    fx[i] += f0, fy[i] += f1, fz[i] += f2;
    fx[j] -= f0, fy[j] -= f1, fz[j] -= f2;
  }
}

/* Force and moment about the body origin (arm x force) of slots [s0, s1) */
static void body_point_loads(int s0, int s1, const double *restrict rx, const double *restrict ry,
                             const double *restrict rz, const double *restrict fx, const double *restrict fy,
                             const double *restrict fz, double *bf) {
  double F0 = 0, F1 = 0, F2 = 0, M0 = 0, M1 = 0, M2 = 0;
  for (int s = s0; s < s1; s++) {
    F0 += fx[s], F1 += fy[s], F2 += fz[s];
    M0 += ry[s] * fz[s] - rz[s] * fy[s];
    M1 += rz[s] * fx[s] - rx[s] * fz[s];
    M2 += rx[s] * fy[s] - ry[s] * fx[s];
  }
  bf[0] += F0, bf[1] += F1, bf[2] += F2, bf[3] += M0, bf[4] += M1, bf[5] += M2;
}

/* The point forces summed onto their bodies. */
static void point_loads_to_bodies(const nm_model *m, nm_data *d) {
  int n = m->size.nlinepoint;
  const double *r = d->linept_arm, *f = d->linept_f;
  for (int b = 0; b < m->size.nbody; b++)
    body_point_loads(m->body_linept[b], m->body_linept[b + 1], r, r + n, r + 2 * n, f, f + n, f + 2 * n,
                     d->bforce + 6 * b);
}

static void line_one(const nm_model *m, nm_data *d, int e) {
  double *out = d->line_out + NM_LINE_NFIELD * e;
  double rate, len = path_length(m, d, e, &rate);
  double rest = m->line_rest[e], elong = len - rest, T = line_tension(m, d, e, len, rate, out);
  if (m->line_law[e] != NM_LINE_MUSCLE) out[LO_FPE] = T;
  out[LO_LEN] = len;
  out[LO_ELONG] = elong;
  out[LO_RATE] = rate;
  out[LO_T] = T;
  out[LO_EPS] = elong / rest;
  out[LO_EPSRATE] = rate / rest;
  nm_note_load(d, 2, e, fabs(T));
  if (T != 0) path_loads(m, d, e, T);
}

void nm_line_loads(const nm_model *m, nm_data *d) {
  path_kinematics(m, d);
  for (int e = 0; e < m->size.nline; e++) line_one(m, d, e);
  point_loads_to_bodies(m, d);
}

/* World path points in path order (x y z per point) from the last
 * evaluation, into d->linept_xpos (outputs). */
void nm_line_points(const nm_model *m, nm_data *d) {
  int n = m->size.nlinepoint;
  for (int p = 0; p < n; p++)
    for (int k = 0; k < 3; k++) d->linept_xpos[3 * p + k] = d->linept_x[k * n + m->linept_slot[p]];
}

/* Tangents (nm_jac.c): the length's gradient, point k along
 * u_{k-1} - u_k, and the tension's slopes in length and rate by central
 * differences of the law (piecewise laws have no derivative at their
 * kinks; the difference gives the mean of the two sides). */
void nm_line_tangents(const nm_model *m, nm_data *d) {
  int npt = m->size.nlinepoint;
  for (int e = 0; e < m->size.nline; e++) {
    int adr = m->line_adr[e], n = m->line_npoint[e];
    const double *dir = d->linept_dir + 3 * adr, *out = d->line_out + NM_LINE_NFIELD * e;
    double len = out[LO_LEN], rate = out[LO_RATE], scratch[NM_LINE_NFIELD];
    double dl = 1e-6 * m->line_rest[e], dr = 1e-6 * m->line_rest[e]; /* 1e-6 strain, 1e-6 strain/s */
    double k = (line_tension(m, d, e, len + dl, rate, scratch) - line_tension(m, d, e, len - dl, rate, scratch)) /
               (2 * dl);
    double c = (line_tension(m, d, e, len, rate + dr, scratch) - line_tension(m, d, e, len, rate - dr, scratch)) /
               (2 * dr);
    if (k == 0 && c == 0) continue;
    nm_jdir_begin(m, d);
    for (int p = 0; p < n; p++) {
      double a[3] = {0, 0, 0};
      if (p > 0) nm_addto3(a, dir + 3 * (p - 1));
      if (p + 1 < n) nm_subfrom3(a, dir + 3 * p);
      int sl = m->linept_slot[adr + p];
      double x[3] = {d->linept_x[sl], d->linept_x[npt + sl], d->linept_x[2 * npt + sl]};
      nm_jdir_point(m, d, m->linept_body[adr + p], x, a);
    }
    nm_jdir_end(m, d, k, c, NULL);
  }
}
