/* demfem_contact.h -- contact laws between two spheres, as C11 static inline functions.
 *
 * Part of libdemfem (C11, no LAMMPS includes). Used by the LAMMPS pair style
 * demfem/granular (src/DEMFEM/pair_demfem_granular.cpp) and tested on its own in
 * unittest/core/test_contact*.c.  Compiles as C11 and as C++.
 *
 * Units: any consistent set (LAMMPS "si", "cgs", "lj", ...). Below, [L] length, [T] time,
 * [M] mass, [F] force = M L / T^2, [E] energy = F L.
 *
 * Geometry and sign conventions (the same as LAMMPS pair granular):
 *   n      = (x_i - x_j) / r, unit normal pointing from j to i
 *   delta  = R_i + R_j - r, overlap [L] (positive when touching)
 *   R_eff  = R_i R_j / (R_i + R_j) [L]
 *   a      = sqrt(delta R_eff), contact radius [L] (Hertz)
 *   v_r    = v_i - v_j, relative velocity [L/T]
 *   v_t    = v_r - (v_r.n) n + n x (R_i w_i + R_j w_j), relative tangential velocity at contact
 *            (for a bond: n x (d_i w_i + d_j w_j) with the lever arms d_i = R_i r/(R_i+R_j),
 *            d_j = R_j r/(R_i+R_j), d_i + d_j = r, see demfem_contact_bond)
 *   w_r    = w_i - w_j, relative angular velocity [1/T]
 *   v_roll = R_eff (w_r x n), relative rolling velocity [L/T]
 *   w_tw   = w_r . n, relative twisting rate [1/T]
 *   The force f is the force on i; j receives -f.  Torques on i and j are returned apart.
 *
 * History (per contact, owned by the caller; all zero for a new contact):
 *   hist[ioff_t + 0..2]  tangential spring displacement xi_t [L]        (antisymmetric in i<->j)
 *   hist[ioff_r + 0..2]  rolling spring displacement xi_r [L]           (symmetric in i<->j)
 *   hist[ioff_tw]        twisting spring angle theta [rad]              (symmetric in i<->j)
 *   hist[ioff_b + 0]     bond state: 0 never bonded, 1 bonded, -1 bond broken   (symmetric)
 *   hist[ioff_b + 1]     bond reference overlap delta_0 [L] (overlap at bonding) (symmetric)
 *   hist[c->ioff_d + ...] previous-step forces, torques, overlap and spring energy for the
 *                        dissipated work (see demfem_contact.ioff_d and
 *                        demfem_contact_diss_history_sign())
 *   An offset < 0 means "not stored".  When the caller swaps i and j (e.g. after a neighbor
 *   list rebuild) it must negate the antisymmetric entries and keep the symmetric ones; see
 *   demfem_contact_history_sign().
 *
 * The normal, damping, tangential, rolling and twisting laws follow the formulas of LAMMPS
 * pair granular (29Sep2021) operation by operation, so that both give bitwise-close numbers.
 */
#ifndef DEMFEM_CONTACT_H
#define DEMFEM_CONTACT_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- model identifiers ---------------------------------------------------------------- */
enum demfem_normal_model {
  DEMFEM_NORMAL_HOOKE = 0,         /* F = k_n delta;          k_n [F/L]                       */
  DEMFEM_NORMAL_HERTZ = 1,         /* F = k_n a delta;        k_n [F/L^2]                     */
  DEMFEM_NORMAL_HERTZ_MATERIAL = 2 /* F = 4/3 E* a delta;     k_n = 4/3 E* [F/L^2] (pressure) */
};
enum demfem_damping_model {
  DEMFEM_DAMPING_VELOCITY = 0,         /* eta_n = eta_n0                     [F T/L]          */
  DEMFEM_DAMPING_MASS_VELOCITY = 1,    /* eta_n = eta_n0 m_eff               eta_n0 [1/T]     */
  DEMFEM_DAMPING_VISCOELASTIC = 2,     /* eta_n = eta_n0 a m_eff             eta_n0 [1/(T L)] */
  DEMFEM_DAMPING_TSUJI = 3,            /* eta_n = alpha(e) sqrt(m_eff k'), k' = F_ne/delta      */
  DEMFEM_DAMPING_COEFF_RESTITUTION = 4 /* eta_n = eta(e) sqrt(m_eff k'),  eta(e) exact for Hooke */
};
enum demfem_tangential_model {
  DEMFEM_TANGENTIAL_LINEAR_NOHISTORY = 0, /* F_t = -min(mu F_n, eta_t |v_t|) v_t/|v_t|        */
  DEMFEM_TANGENTIAL_LINEAR_HISTORY = 1,   /* F_t = -k_t xi_t - eta_t v_t, |F_t| <= mu F_n     */
  DEMFEM_TANGENTIAL_MINDLIN = 2           /* as linear_history with k_t -> k_t a              */
};
enum demfem_rolling_model { DEMFEM_ROLLING_NONE = 0, DEMFEM_ROLLING_SDS = 1 };
enum demfem_twisting_model {
  DEMFEM_TWISTING_NONE = 0,
  DEMFEM_TWISTING_SDS = 1,
  DEMFEM_TWISTING_MARSHALL = 2
};

/* ---- per type pair parameters ---------------------------------------------------------- */
typedef struct demfem_contact_params {
  int normal, damping, tangential, rolling, twisting; /* enums above */
  int limit_damping;  /* 1: total normal force clipped at 0 (no attraction from damping)  */
  double kn;          /* normal stiffness: hooke [F/L], hertz [F/L^2], hertz/material 4/3 E* */
  double damp_n;      /* eta_n0 (see damping model), or the converted Tsuji / restitution factor */
  double kt;          /* tangential stiffness: linear_history [F/L], mindlin [F/L^2] (8 G*) */
  double damp_t;      /* tangential damping as a ratio of the normal damping eta_n [-]      */
  double mu_t;        /* sliding friction coefficient [-]                                    */
  double kr, damp_r, mu_r;    /* rolling: k_r [F/L], eta_r [F T/L], mu_r [-]                 */
  double ktw, damp_tw, mu_tw; /* twisting sds: k_tw [F L/rad], eta_tw [F L T/rad], mu_tw [L] */
  /* bonded contact (used while hist[ioff_b] == 1) */
  int bond;            /* 1 if contacts of this type pair may be bonded                      */
  double bkn, bkt;     /* bond normal and tangential stiffness [F/L]                         */
  double bkr;          /* bond rolling stiffness on xi_r [F/L]; moment = R_eff n x (-bkr xi_r) */
  double bktw;         /* bond twisting stiffness [F L/rad]                                  */
  double bdamp;        /* bond viscous damping on v_n and v_t [F T/L]                        */
  double bfn_max;      /* breaks when the tensile normal force exceeds this [F] (<=0: never)  */
  double bft_max;      /* ... when |F_t| exceeds this [F]                                     */
  double bmr_max;      /* ... when |M_roll| exceeds this [F L]                                */
  double bmt_max;      /* ... when |M_twist| exceeds this [F L]                               */
} demfem_contact_params;

/* ---- per contact input and output ------------------------------------------------------- */
typedef struct demfem_contact {
  /* input */
  double n[3];         /* unit normal from j to i                                  [-]   */
  double del[3];       /* x_i - x_j (only used by demfem_contact_eval_gran)        [L]   */
  double r;            /* centre distance                                          [L]   */
  double radi, radj;   /* radii                                                    [L]   */
  double meff;         /* effective mass m_i m_j/(m_i+m_j)                         [M]   */
  double vr[3];        /* v_i - v_j                                                [L/T] */
  const double *wi;    /* angular velocity of i                                    [1/T] */
  const double *wj;    /* angular velocity of j                                    [1/T] */
  double dt;           /* time step                                                [T]   */
  int update;          /* 1: advance history by dt and accumulate dissipation; 0: evaluate only */
  int first;           /* 1 if the spheres did not touch at the previous step (new contact)  */
  double maxgap;       /* a bond breaks when the gap r - R_i - R_j exceeds this (<= 0: never) */
  int track;           /* 1: compute c->dissipated (when update); 0: skip that bookkeeping   */
  int ioff_d;          /* offset of the dissipation-bookkeeping history entries, or -1; all
                        * of the previous step: [0..2] force on i without the elastic normal
                        * force [F], [3..5] n x F_t [F], [6] overlap delta [L], [7] energy of
                        * the tangential+rolling+twisting springs [E], and if diss_rt
                        * [8..10] rolling + twisting torque on i [F L] */
  int diss_rt;         /* 1 if that block has the entries 8..10 (some type pair has rolling or
                        * twisting resistance): DEMFEM_CONTACT_NDISS entries, else
                        * DEMFEM_CONTACT_NDISS_NORT */
  /* output */
  double fn;           /* total normal force (positive: repulsive)                 [F]   */
  double fs[3];        /* tangential force on i                                    [F]   */
  double f[3];         /* total force on i = fn n + fs                             [F]   */
  double tor[3];       /* n x fs; torque on i is -dist_i tor, on j -dist_j tor      [F]   */
  double dist_i, dist_j; /* lever arms R_i - delta/2, R_j - delta/2 (bond: R_i r/(R_i+R_j),
                          * R_j r/(R_i+R_j))                                       [L]   */
  double ttw[3];       /* twisting torque on i; j receives -ttw                    [F L] */
  double troll[3];     /* rolling torque on i; j receives -troll                   [F L] */
  double energy;       /* elastic energy stored in all springs after this call     [E]   */
  double dissipated;   /* work dissipated in this step (damping + slip + breakage) [E]   */
  int broke;           /* 1 if the bond broke in this call                                */
} demfem_contact;

/* The force loop of the pair style calls demfem_contact_eval with compile-time model
 * identifiers; forcing it inline lets the compiler drop the unused branches. */
#if defined(__GNUC__) || defined(__clang__)
#define DEMFEM_CONTACT_INLINE static inline __attribute__((always_inline))
#define DEMFEM_CONTACT_NOINLINE static __attribute__((noinline, unused))
#else
#define DEMFEM_CONTACT_INLINE static inline
#define DEMFEM_CONTACT_NOINLINE static inline
#endif

#define DEMFEM_CONTACT_EPSILON 1e-10
/* sizes of the dissipation-bookkeeping history block, with and without the rolling and
 * twisting torque (demfem_contact.diss_rt) */
#define DEMFEM_CONTACT_NDISS 11
#define DEMFEM_CONTACT_NDISS_NORT 8
#define DEMFEM_CONTACT_PI 3.14159265358979323846

static inline double demfem_contact_sq(double x) { return x * x; }

/* Tsuji damping factor alpha(e) from the coefficient of restitution e (as in LAMMPS). */
static inline double demfem_contact_tsuji_alpha(double e)
{
  double e2 = e * e, e3 = e2 * e, e4 = e2 * e2;
  return 1.2728 - 4.2783 * e + 11.087 * e2 - 22.348 * e3 + 27.467 * e4 - 18.022 * (e4 * e) +
      4.8218 * (e2 * e4);
}

/* Damping factor giving restitution e for a linear spring-dashpot:
 * eta = -2 ln e / sqrt(pi^2 + ln^2 e), eta_n = eta sqrt(m_eff k).  e in (0,1]. */
static inline double demfem_contact_restitution_eta(double e)
{
  double le = log(e);
  return -2.0 * le / sqrt(DEMFEM_CONTACT_PI * DEMFEM_CONTACT_PI + le * le);
}

/* Effective modulus E* = ((1-nu_i^2)/E_i + (1-nu_j^2)/E_j)^-1 and the Mindlin shear
 * modulus G* = (2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j)^-1 (both [F/L^2]). */
static inline double demfem_contact_mix_E(double Ei, double Ej, double nui, double nuj)
{
  return 1 / ((1 - nui * nui) / Ei + (1 - nuj * nuj) / Ej);
}
static inline double demfem_contact_mix_G(double Ei, double Ej, double nui, double nuj)
{
  return 1 / ((2 * (2 - nui) * (1 + nui) / Ei) + (2 * (2 - nuj) * (1 + nuj) / Ej));
}

/* Sign of history entry k under exchange of i and j, for a layout with offsets (see top). */
static inline double demfem_contact_history_sign(int k, int ioff_t, int legacy_sign)
{
  if (ioff_t >= 0 && k >= ioff_t && k < ioff_t + 3) return -1.0;
  return legacy_sign ? -1.0 : 1.0;
}

/* The same for entry k (0 <= k < DEMFEM_CONTACT_NDISS) of the dissipation-bookkeeping block:
 * the force and the rolling + twisting torque on i change sign with i<->j; n x F_t, the
 * overlap and the energy do not. */
static inline double demfem_contact_diss_history_sign(int k)
{
  return (k < 3 || k >= 8) ? -1.0 : 1.0;
}

/* Dissipation of a history spring over one step, by the trapezoidal rule that velocity Verlet
 * applies to the work:  D = 1/2 k (h_old + h_new) . (v dt) - (1/2 k |h_new|^2 - 1/2 k |h_old|^2).
 * It vanishes for an elastic (non-slipping) increment h_new = h_old + v dt and equals the
 * energy released by slip otherwise.  n = 3 for vectors, 1 for the twisting angle. */
DEMFEM_CONTACT_INLINE double demfem_contact_spring_diss(double k, const double *hold, const double *hnew,
                                                const double *v, double dt, int n)
{
  double w = 0.0, e = 0.0;
  int m;
  for (m = 0; m < n; m++) {
    w += (hold[m] + hnew[m]) * v[m];
    e += hnew[m] * hnew[m] - hold[m] * hold[m];
  }
  return 0.5 * k * (w * dt - e);
}

/* Project a history vector into the tangent plane, keeping its magnitude (Luding 2008), when
 * its normal component matters, |h . n| kfac > epsilon crit (the test and the arithmetic of
 * pair granular, so that both stay bitwise equal).  Used for the tangential and rolling
 * springs and the bonds (kfac = 1, crit = 0: always). */
DEMFEM_CONTACT_INLINE void demfem_contact_rotate(double *h, const double *n, double kfac,
                                                 double crit)
{
  double hn = h[0] * n[0] + h[1] * n[1] + h[2] * n[2];
  if (fabs(hn) * kfac > DEMFEM_CONTACT_EPSILON * crit) {
    double mag = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    double prj, s;
    h[0] -= hn * n[0];
    h[1] -= hn * n[1];
    h[2] -= hn * n[2];
    prj = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    if (prj > 0) s = mag / prj;
    else s = 0;
    h[0] *= s;
    h[1] *= s;
    h[2] *= s;
  }
}

/* Coulomb limit of a history spring with a dashpot, F = -k h - eta v (tangential or rolling):
 * if |F| > Fcrit, scale F to Fcrit and set h so that -k h - eta v is that force (the return
 * mapping of pair granular, with its arithmetic); *h2 = |h|^2 is updated with h. */
DEMFEM_CONTACT_INLINE void demfem_contact_coulomb(double *h, double *h2, double *f1, double *f2,
                                                  double *f3, double k, double eta,
                                                  const double *v, double Fcrit)
{
  const double f = sqrt(*f1 * *f1 + *f2 * *f2 + *f3 * *f3);
  if (f > Fcrit) {
    if (sqrt(*h2) != 0.0) {
      h[0] = -1.0 / k * (Fcrit * *f1 / f + eta * v[0]);
      h[1] = -1.0 / k * (Fcrit * *f2 / f + eta * v[1]);
      h[2] = -1.0 / k * (Fcrit * *f3 / f + eta * v[2]);
      *f1 *= Fcrit / f;
      *f2 *= Fcrit / f;
      *f3 *= Fcrit / f;
    } else
      *f1 = *f2 = *f3 = 0.0;
    *h2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
  }
}

/* Bonded contact: normal, tangential, rolling and twisting springs that carry tension.
 * Called by demfem_contact_eval when hist[ioff_b] == 1.  Breakage (force or moment above its
 * limit) turns the bond into state -1, clears the spring histories and releases the stored
 * energy into c->dissipated; the contact is then evaluated as an ordinary contact (if touching)
 * by the caller on the next call. Returns 1 if the bond holds, 0 if it broke.
 *
 * Lever arms: the bond's contact point divides the centre line in the ratio R_i : R_j, at
 * d_i = R_i r/(R_i+R_j) from i and d_j = R_j r/(R_i+R_j) from j (d_i + d_j = r for any gap or
 * overlap).  The tangential velocity v_t = v_r - v_n n + n x (d_i w_i + d_j w_j) and the
 * torques -d_i n x F_t, -d_j n x F_t use the same arms, so that the power of the shear force
 * is F_t . v_t (energy balance), a rigid rotation w_i = w_j = w, v_r = w x (r n) gives v_t = 0
 * (objectivity: no energy stored by rigid-body motion) and the torques balance the moment of
 * the forces (angular momentum).  With the arms R_i, R_j a rigid rotation gives
 * v_t = g (w x n), g = r - R_i - R_j, which loads the spring of a gapped or overlapped bond. */
DEMFEM_CONTACT_NOINLINE int demfem_contact_bond(const demfem_contact_params *p, demfem_contact *c,
                                      double *hist, int ioff_t, int ioff_r, int ioff_tw,
                                      int ioff_b, const double *relrot,
                                      double Reff, double delta)
{
  const double *n = c->n;
  const double dt = c->dt;
  double *ht = hist + ioff_t, *hr = hist + ioff_r;
  double vnnr = c->vr[0] * n[0] + c->vr[1] * n[1] + c->vr[2] * n[2];
  const double lfac = c->r / (c->radi + c->radj);
  const double di = c->radi * lfac, dj = c->radj * lfac;
  const double *wi = c->wi, *wj = c->wj;
  double vtr[3], wd[3];
  double dn = delta - hist[ioff_b + 1];
  double fne = p->bkn * dn, fdn = -p->bdamp * vnnr;
  double fs[3], fr[3], mtw = 0.0, theta = 0.0, vrl[3] = {0.0, 0.0, 0.0}, magtwist = 0.0;
  double ft2, fsm, frm;
  int k;

  double htold[3] = {ht[0], ht[1], ht[2]}, hrold[3] = {0.0, 0.0, 0.0}, thold = 0.0;
  for (k = 0; k < 3; k++) wd[k] = di * wi[k] + dj * wj[k];
  vtr[0] = c->vr[0] - n[0] * vnnr + (n[1] * wd[2] - n[2] * wd[1]);
  vtr[1] = c->vr[1] - n[1] * vnnr + (n[2] * wd[0] - n[0] * wd[2]);
  vtr[2] = c->vr[2] - n[2] * vnnr + (n[0] * wd[1] - n[1] * wd[0]);
  if (c->update) {
    demfem_contact_rotate(ht, n, 1.0, 0.0);
    for (k = 0; k < 3; k++) ht[k] += vtr[k] * dt;
  }
  for (k = 0; k < 3; k++) fs[k] = -p->bkt * ht[k] - p->bdamp * vtr[k];
  fr[0] = fr[1] = fr[2] = 0.0;
  if (ioff_r >= 0) {
    vrl[0] = Reff * (relrot[1] * n[2] - relrot[2] * n[1]);
    vrl[1] = Reff * (relrot[2] * n[0] - relrot[0] * n[2]);
    vrl[2] = Reff * (relrot[0] * n[1] - relrot[1] * n[0]);
    for (k = 0; k < 3; k++) hrold[k] = hr[k];
    if (c->update) {
      demfem_contact_rotate(hr, n, 1.0, 0.0);
      for (k = 0; k < 3; k++) hr[k] += vrl[k] * dt;
    }
    for (k = 0; k < 3; k++) fr[k] = -p->bkr * hr[k];
  }
  if (ioff_tw >= 0) {
    magtwist = relrot[0] * n[0] + relrot[1] * n[1] + relrot[2] * n[2];
    thold = hist[ioff_tw];
    if (c->update) hist[ioff_tw] += magtwist * dt;
    theta = hist[ioff_tw];
    mtw = -p->bktw * theta;
  }

  c->energy = 0.5 * p->bkn * dn * dn;
  ft2 = ht[0] * ht[0] + ht[1] * ht[1] + ht[2] * ht[2];
  c->energy += 0.5 * p->bkt * ft2;
  if (ioff_r >= 0) c->energy += 0.5 * p->bkr * (hr[0] * hr[0] + hr[1] * hr[1] + hr[2] * hr[2]);
  if (ioff_tw >= 0) c->energy += 0.5 * p->bktw * theta * theta;

  /* breakage */
  fsm = sqrt(fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]);
  frm = Reff * sqrt(fr[0] * fr[0] + fr[1] * fr[1] + fr[2] * fr[2]);
  if (((p->bfn_max > 0.0 && -(fne + fdn) > p->bfn_max) || (p->bft_max > 0.0 && fsm > p->bft_max) ||
       (c->maxgap > 0.0 && -delta > c->maxgap) ||
       (p->bmr_max > 0.0 && frm > p->bmr_max) || (p->bmt_max > 0.0 && fabs(mtw) > p->bmt_max)) &&
      c->update) {
    {
      /* velocity Verlet applies half of the last step's spring work to the kinetic energy
       * when the force drops to zero: the energy lost is the mean of the bond energies
       * before and after the step, E - 1/2 dE with dE = -P dt (P: power of the springs) */
      double P = fne * vnnr + (-p->bkt * ht[0]) * vtr[0] + (-p->bkt * ht[1]) * vtr[1] +
          (-p->bkt * ht[2]) * vtr[2] + fr[0] * vrl[0] + fr[1] * vrl[1] + fr[2] * vrl[2] +
          mtw * magtwist;
      c->dissipated += c->energy + 0.5 * P * dt;
      hist[ioff_b] = -1.0;
      hist[ioff_b + 1] = 0.0;
      for (k = 0; k < 3; k++) ht[k] = 0.0;
      if (ioff_r >= 0)
        for (k = 0; k < 3; k++) hr[k] = 0.0;
      if (ioff_tw >= 0) hist[ioff_tw] = 0.0;
      if (c->ioff_d >= 0)
        for (k = 0; k < (c->diss_rt ? DEMFEM_CONTACT_NDISS : DEMFEM_CONTACT_NDISS_NORT); k++)
          hist[c->ioff_d + k] = 0.0;
      c->broke = 1;
    }
    c->energy = 0.0;
    return 0;
  }

  if (c->update && c->track) {
    c->dissipated += (p->bdamp * vnnr * vnnr +
                      p->bdamp * (vtr[0] * vtr[0] + vtr[1] * vtr[1] + vtr[2] * vtr[2])) * dt;
    c->dissipated += demfem_contact_spring_diss(p->bkt, htold, ht, vtr, dt, 3);
    if (ioff_r >= 0) c->dissipated += demfem_contact_spring_diss(p->bkr, hrold, hr, vrl, dt, 3);
    if (ioff_tw >= 0)
      c->dissipated += demfem_contact_spring_diss(p->bktw, &thold, &theta, &magtwist, dt, 1);
  }
  /* a bond's shear force acts with the lever arms d_i, d_j (d_i + d_j = r), the arms its
   * spring kinematics (v_t) uses, so that its work is exactly fs . v_t */
  c->dist_i = di;
  c->dist_j = dj;
  c->fn = fne + fdn;
  for (k = 0; k < 3; k++) c->fs[k] = fs[k];
  c->f[0] = n[0] * c->fn + fs[0];
  c->f[1] = n[1] * c->fn + fs[1];
  c->f[2] = n[2] * c->fn + fs[2];
  c->tor[0] = n[1] * fs[2] - n[2] * fs[1];
  c->tor[1] = n[2] * fs[0] - n[0] * fs[2];
  c->tor[2] = n[0] * fs[1] - n[1] * fs[0];
  c->ttw[0] = mtw * n[0];
  c->ttw[1] = mtw * n[1];
  c->ttw[2] = mtw * n[2];
  c->troll[0] = Reff * (n[1] * fr[2] - n[2] * fr[1]);
  c->troll[1] = Reff * (n[2] * fr[0] - n[0] * fr[2]);
  c->troll[2] = Reff * (n[0] * fr[1] - n[1] * fr[0]);
  return 1;
}

/* Evaluate one contact.  The model identifiers are passed as arguments (not read from p) so
 * that a caller can pass compile-time constants and let the compiler drop unused branches;
 * pass p->normal etc. for the general case.
 *
 * Preconditions: the spheres touch (delta > 0) or the contact is bonded (hist[ioff_b] == 1).
 * On return c->f, c->tor, c->dist_i/j, c->ttw, c->troll hold the forces and torques; c->energy the
 * elastic energy (normal + tangential + rolling + twisting springs, or the bond springs);
 * c->dissipated the work dissipated in this step (only when c->update):
 *   damping:  (F_damp . v) dt with the velocities of this call (normal, tangential, rolling,
 *             twisting dashpots);
 *   slip:     E_trial - E_after, the spring energy released by the Coulomb return mapping
 *             (sliding, rolling and twisting), which equals F . (slip increment) at the
 *             midpoint of the return mapping;
 *   breakage: the bond energy stored at the moment it breaks. */
DEMFEM_CONTACT_INLINE void demfem_contact_eval_mode(const demfem_contact_params *p,
                                                    demfem_contact *c, double *hist, int ioff_t,
                                                    int ioff_r, int ioff_tw, int ioff_b,
                                                    int normal, int damping, int tangential,
                                                    int rolling, int twisting, int exact_mode)
{
  const double *n = c->n;
  const double *wi = c->wi, *wj = c->wj;
  const double dt = c->dt;
  const double radi = c->radi, radj = c->radj;
  const double radsum = radi + radj;
  /* exact bookkeeping (previous-step forces in the history) or the fallback; a compile-time
   * exact_mode lets the compiler drop the other one */
  const int exact = exact_mode < 0 ? (c->ioff_d >= 0) : exact_mode;
  const double Reff = radi * radj / radsum;
  const double delta = radsum - c->r;
  const double dR = delta * Reff;
  double vnnr, vn[3], vt[3], wr[3], vtr[3], vrel;
  double knfac, Fne, a = 0.0, damp_normal, damp_normal_prefactor, Fdamp, Fntot, Fncrit, Fscrit;
  double k_tangential, damp_tangential, fs1 = 0.0, fs2 = 0.0, fs3 = 0.0, fs;
  double relrot[3] = {0.0, 0.0, 0.0};
  double fr1 = 0.0, fr2 = 0.0, fr3 = 0.0, magtortwist = 0.0;
  double energy = 0.0, diss = 0.0, ddiss = 0.0, fsold[3] = {0.0, 0.0, 0.0};
  /* Damping work is booked as F_damp(n+1) . v(n+1/2) dt.  Against the trapezoidal rule
   * 1/2 (F(n) + F(n+1)) . v(n+1/2) dt that velocity Verlet applies to the kinetic energy, the
   * sum of these over one contact differs, for F = -eta v, by -1/4 eta (v_first^2 - v_open^2) dt
   * plus terms of second order: book 3/4 of the first step, and 1/4 eta v^2 dt at the step the
   * contact opens (demfem_contact_open_damping). */
  const double dfac = c->first ? 0.75 : 1.0;
  int just_broke = 0;
  /* Without update (single(), setup) the energy is that of the stored springs: the Coulomb
   * cap may act again on a copy of the history when the velocities have changed since the
   * force computation, which must not change the reported energy. */
  double h2stored = 0.0;
  double diss_break = 0.0, e_normal = 0.0;

  c->broke = 0;
  c->dissipated = 0.0;

  vnnr = c->vr[0] * n[0] + c->vr[1] * n[1] + c->vr[2] * n[2];
  vn[0] = n[0] * vnnr;
  vn[1] = n[1] * vnnr;
  vn[2] = n[2] * vnnr;
  vt[0] = c->vr[0] - vn[0];
  vt[1] = c->vr[1] - vn[1];
  vt[2] = c->vr[2] - vn[2];
  wr[0] = (radi * wi[0] + radj * wj[0]);
  wr[1] = (radi * wi[1] + radj * wj[1]);
  wr[2] = (radi * wi[2] + radj * wj[2]);
  vtr[0] = vt[0] - (n[2] * wr[1] - n[1] * wr[2]);
  vtr[1] = vt[1] - (n[0] * wr[2] - n[2] * wr[0]);
  vtr[2] = vt[2] - (n[1] * wr[0] - n[0] * wr[1]);
  if (rolling != DEMFEM_ROLLING_NONE || twisting != DEMFEM_TWISTING_NONE || ioff_b >= 0) {
    relrot[0] = wi[0] - wj[0];
    relrot[1] = wi[1] - wj[1];
    relrot[2] = wi[2] - wj[2];
  }
  c->dist_i = radi - 0.5 * delta;
  c->dist_j = radj - 0.5 * delta;

  /* ---- bonded contact ---- */
  if (ioff_b >= 0 && hist[ioff_b] == 1.0) {
    if (demfem_contact_bond(p, c, hist, ioff_t, ioff_r, ioff_tw, ioff_b, relrot, Reff, delta))
      return;
    if (delta <= 0.0) { /* broken and not touching: no force */
      c->fn = 0.0;
      c->f[0] = c->f[1] = c->f[2] = 0.0;
      c->fs[0] = c->fs[1] = c->fs[2] = 0.0;
      c->tor[0] = c->tor[1] = c->tor[2] = 0.0;
      c->ttw[0] = c->ttw[1] = c->ttw[2] = 0.0;
      c->troll[0] = c->troll[1] = c->troll[2] = 0.0;
      c->energy = 0.0;
      return;
    }
    diss = c->dissipated; /* breakage energy; now continue as an ordinary contact */
    just_broke = 1;
  }

  /* ---- normal force ---- */
  knfac = p->kn;
  Fne = knfac * delta;
  a = sqrt(dR);
  if (normal != DEMFEM_NORMAL_HOOKE) {
    Fne *= a;
    knfac *= a;
  }

  if (damping == DEMFEM_DAMPING_VELOCITY) damp_normal = 1;
  else if (damping == DEMFEM_DAMPING_MASS_VELOCITY) damp_normal = c->meff;
  else if (damping == DEMFEM_DAMPING_VISCOELASTIC) damp_normal = a * c->meff;
  else damp_normal = sqrt(c->meff * knfac); /* tsuji, coeff_restitution */

  damp_normal_prefactor = p->damp_n * damp_normal;
  Fdamp = -damp_normal_prefactor * vnnr;
  Fntot = Fne + Fdamp;
  if (p->limit_damping && (Fntot < 0.0)) Fntot = 0.0;
  Fncrit = fabs(Fntot);
  Fscrit = p->mu_t * Fncrit;

  if (c->update && c->track && !exact) ddiss -= (Fntot - Fne) * vnnr * dt; /* applied damping force . v_n dt */
  if (normal == DEMFEM_NORMAL_HOOKE) energy = 0.5 * Fne * delta;
  else energy = 0.4 * Fne * delta;
  /* a bond that broke in compression becomes an ordinary contact whose normal spring energy
   * appears at once: book it (negative) so that the balance closes */
  if (just_broke) diss -= energy + 0.5 * Fne * vnnr * dt;
  diss_break = diss;
  e_normal = energy;

  /* ---- tangential force ---- */
  k_tangential = p->kt;
  damp_tangential = p->damp_t * damp_normal_prefactor;

  if (tangential != DEMFEM_TANGENTIAL_LINEAR_NOHISTORY) {
    double *h = hist + ioff_t;
    double h2, hold[3];
    hold[0] = h[0];
    hold[1] = h[1];
    hold[2] = h[2];
    if (tangential == DEMFEM_TANGENTIAL_MINDLIN) k_tangential *= a;
    if (c->update) {
      demfem_contact_rotate(h, n, k_tangential, Fscrit);
      h[0] += vtr[0] * dt;
      h[1] += vtr[1] * dt;
      h[2] += vtr[2] * dt;
    }
    fs1 = -k_tangential * h[0] - damp_tangential * vtr[0];
    fs2 = -k_tangential * h[1] - damp_tangential * vtr[1];
    fs3 = -k_tangential * h[2] - damp_tangential * vtr[2];
    h2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    h2stored = h2; /* the stored state (what single() reports, see below) */

    demfem_contact_coulomb(h, &h2, &fs1, &fs2, &fs3, k_tangential, damp_tangential, vtr, Fscrit);
    {
      double eafter = 0.5 * k_tangential * (c->update ? h2 : h2stored);
      energy += eafter;
      if (c->update && c->track && !exact) {
        /* damping part of the applied force (fs minus the elastic -k h) times v_t dt, and
         * the spring's slip dissipation */
        double fel0 = -k_tangential * h[0], fel1 = -k_tangential * h[1],
               fel2 = -k_tangential * h[2];
        ddiss -= ((fs1 - fel0) * vtr[0] + (fs2 - fel1) * vtr[1] + (fs3 - fel2) * vtr[2]) * dt;
        diss += demfem_contact_spring_diss(k_tangential, hold, h, vtr, dt, 3);
        fsold[0] = -k_tangential * hold[0];
        fsold[1] = -k_tangential * hold[1];
        fsold[2] = -k_tangential * hold[2];
        /* Mindlin: k_t = k_t0 a changes with the overlap without work being done
         * (dE = E da/a = -E v_n dt / (2 delta)); book it so the balance closes */
        if (tangential == DEMFEM_TANGENTIAL_MINDLIN) diss += eafter * vnnr * dt / (2.0 * delta);
      }
    }
  } else {
    double Ft;
    vrel = sqrt(vtr[0] * vtr[0] + vtr[1] * vtr[1] + vtr[2] * vtr[2]);
    fs = damp_tangential * vrel;
    if (vrel != 0.0) Ft = (Fscrit < fs ? Fscrit : fs) / vrel;
    else Ft = 0.0;
    fs1 = -Ft * vtr[0];
    fs2 = -Ft * vtr[1];
    fs3 = -Ft * vtr[2];
    if (c->update && c->track && !exact) ddiss -= (fs1 * vtr[0] + fs2 * vtr[1] + fs3 * vtr[2]) * dt;
  }

  /* ---- rolling resistance (SDS) ---- */
  if (rolling != DEMFEM_ROLLING_NONE) {
    double *h = hist + ioff_r;
    double vrl1 = Reff * (relrot[1] * n[2] - relrot[2] * n[1]);
    double vrl2 = Reff * (relrot[2] * n[0] - relrot[0] * n[2]);
    double vrl3 = Reff * (relrot[0] * n[1] - relrot[1] * n[0]);
    double k_roll = p->kr, damp_roll = p->damp_r, Frcrit = p->mu_r * Fncrit, h2;
    double hold[3], vrl[3];
    hold[0] = h[0];
    hold[1] = h[1];
    hold[2] = h[2];
    vrl[0] = vrl1;
    vrl[1] = vrl2;
    vrl[2] = vrl3;
    if (c->update) {
      demfem_contact_rotate(h, n, k_roll, Frcrit);
      h[0] += vrl1 * dt;
      h[1] += vrl2 * dt;
      h[2] += vrl3 * dt;
    }
    fr1 = -k_roll * h[0] - damp_roll * vrl1;
    fr2 = -k_roll * h[1] - damp_roll * vrl2;
    fr3 = -k_roll * h[2] - damp_roll * vrl3;
    h2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    h2stored = h2;
    demfem_contact_coulomb(h, &h2, &fr1, &fr2, &fr3, k_roll, damp_roll, vrl, Frcrit);
    {
      double eafter = 0.5 * k_roll * (c->update ? h2 : h2stored);
      energy += eafter;
      if (c->update && c->track && !exact) {
        double fel0 = -k_roll * h[0], fel1 = -k_roll * h[1], fel2 = -k_roll * h[2];
        ddiss -= ((fr1 - fel0) * vrl1 + (fr2 - fel1) * vrl2 + (fr3 - fel2) * vrl3) * dt;
        diss += demfem_contact_spring_diss(k_roll, hold, h, vrl, dt, 3);
      }
    }
  }

  /* ---- twisting resistance ---- */
  if (twisting != DEMFEM_TWISTING_NONE) {
    double magtwist = relrot[0] * n[0] + relrot[1] * n[1] + relrot[2] * n[2];
    double k_twist, damp_twist, mu_twist, signtwist, Mtcrit, th, thold = hist[ioff_tw];
    if (twisting == DEMFEM_TWISTING_MARSHALL) {
      k_twist = 0.5 * k_tangential * a * a;
      damp_twist = 0.5 * damp_tangential * a * a;
      mu_twist = (2.0 / 3.0) * a * p->mu_t;
    } else {
      k_twist = p->ktw;
      damp_twist = p->damp_tw;
      mu_twist = p->mu_tw;
    }
    if (c->update) hist[ioff_tw] += magtwist * dt;
    h2stored = hist[ioff_tw] * hist[ioff_tw];
    magtortwist = -k_twist * hist[ioff_tw] - damp_twist * magtwist;
    signtwist = (magtwist > 0) - (magtwist < 0);
    Mtcrit = mu_twist * Fncrit;
    if (fabs(magtortwist) > Mtcrit) {
      hist[ioff_tw] = 1.0 / k_twist * (Mtcrit * signtwist - damp_twist * magtwist);
      magtortwist = -Mtcrit * signtwist;
    }
    th = hist[ioff_tw];
    {
      double eafter = 0.5 * k_twist * (c->update ? th * th : h2stored);
      energy += eafter;
      if (c->update && c->track && !exact) {
        ddiss -= (magtortwist + k_twist * th) * magtwist * dt;
        diss += demfem_contact_spring_diss(k_twist, &thold, &th, &magtwist, dt, 1);
        /* Marshall: k_tw = k_t a^2 / 2 ~ a^m (m = 2, or 3 with Mindlin) changes with the
         * overlap without work being done */
        if (twisting == DEMFEM_TWISTING_MARSHALL)
          diss += eafter * (tangential == DEMFEM_TANGENTIAL_MINDLIN ? 3.0 : 2.0) * vnnr * dt /
              (2.0 * delta);
      }
    }
  }

  /* Lever-arm consistency: the torques use the arms R - delta/2 while v_t uses R (as in LAMMPS
   * pair granular), so the work actually done by the tangential force on the two spheres
   * differs from fs . v_t by -(delta/2) fs . (n x (w_i + w_j)); book the difference, with the
   * mean of the elastic force of the previous step and the force of this one. */
  if (c->update && c->track && !exact) {
    double s0 = wi[0] + wj[0], s1 = wi[1] + wj[1], s2 = wi[2] + wj[2];
    double g1 = 0.5 * (fs1 + fsold[0]), g2 = 0.5 * (fs2 + fsold[1]), g3 = 0.5 * (fs3 + fsold[2]);
    diss += 0.5 * delta *
        (g1 * (n[1] * s2 - n[2] * s1) + g2 * (n[2] * s0 - n[0] * s2) +
         g3 * (n[0] * s1 - n[1] * s0)) * dt;
    diss += dfac * ddiss;
  }

  /* Exact bookkeeping (when the caller keeps the previous step's forces in the history):
   * velocity Verlet changes the kinetic energy by the trapezoidal work 1/2 (F(n) + F(n+1)) .
   * v(n+1/2) dt of each force and torque; the dissipated work of this step is minus that work
   * for the normal dashpot and for the whole tangential, rolling and twisting forces, minus
   * the change of the energy stored in their springs.  The step-n forces are kept as the
   * force on i and the sum and difference of the torques on i and j, so that their work is
   * evaluated with the velocities of this call and no geometry (normal, lever arms) of step
   * n: a rolling or twisting torque recomputed from its force with the new normal would do a
   * work that differs by O(|dn|) per step (a first-order error in the balance). */
  c->fn = Fntot;
  c->fs[0] = fs1;
  c->fs[1] = fs2;
  c->fs[2] = fs3;
  c->f[0] = n[0] * Fntot + fs1;
  c->f[1] = n[1] * Fntot + fs2;
  c->f[2] = n[2] * Fntot + fs3;
  c->tor[0] = n[1] * fs3 - n[2] * fs2;
  c->tor[1] = n[2] * fs1 - n[0] * fs3;
  c->tor[2] = n[0] * fs2 - n[1] * fs1;
  c->ttw[0] = magtortwist * n[0];
  c->ttw[1] = magtortwist * n[1];
  c->ttw[2] = magtortwist * n[2];
  c->troll[0] = Reff * (n[1] * fr3 - n[2] * fr2);
  c->troll[1] = Reff * (n[2] * fr1 - n[0] * fr3);
  c->troll[2] = Reff * (n[0] * fr2 - n[1] * fr1);
  if (c->track && exact) {
    /* (also at setup, without booking: the setup force is the one the first half kick of
     * the run applies).  Written after the outputs and read back from them, which keeps
     * fewer values live through the contact law.  The tangential force's torques are
     * -d_i (n x F_t) on i and -d_j (n x F_t) on j with d = R - delta/2, whose work is
     * -(n x F_t) . (R_i w_i + R_j w_j - delta/2 (w_i + w_j)). */
    double *hd = hist + c->ioff_d;
    const double fd = Fntot - Fne;
    const double e_spr = energy - e_normal;
    const double ho = 0.5 * hd[6], hn = 0.5 * delta;
    double f[3], w = 0.0;
    int k;
    for (k = 0; k < 3; k++) {
      const double b = radi * wi[k] + radj * wj[k], ws = wi[k] + wj[k];
      f[k] = fd * n[k] + c->fs[k];
      w += (hd[k] + f[k]) * c->vr[k] - hd[3 + k] * (b - ho * ws) - c->tor[k] * (b - hn * ws);
    }
    if (rolling != DEMFEM_ROLLING_NONE || twisting != DEMFEM_TWISTING_NONE) {
      for (k = 0; k < 3; k++) {
        const double t = c->ttw[k] + c->troll[k];
        w += (hd[8 + k] + t) * (wi[k] - wj[k]);
        hd[8 + k] = t;
      }
    }
    if (c->update) diss = diss_break - 0.5 * w * dt - (e_spr - hd[7]);
    for (k = 0; k < 3; k++) {
      hd[k] = f[k];
      hd[3 + k] = c->tor[k];
    }
    hd[6] = delta;
    hd[7] = e_spr;
  }
  c->energy = energy;
  c->dissipated = diss;
}

/* Evaluate one contact; the bookkeeping is chosen by c->ioff_d (see demfem_contact_eval_mode:
 * exact_mode 1 or 0 fixes it at compile time, for callers that know c->ioff_d's sign). */
DEMFEM_CONTACT_INLINE void demfem_contact_eval(const demfem_contact_params *p, demfem_contact *c,
                                       double *hist, int ioff_t, int ioff_r, int ioff_tw,
                                       int ioff_b, int normal, int damping, int tangential,
                                       int rolling, int twisting)
{
  demfem_contact_eval_mode(p, c, hist, ioff_t, ioff_r, ioff_tw, ioff_b, normal, damping,
                           tangential, rolling, twisting, -1);
}

/* Elastic energy left in the history springs of a contact that has just opened (delta <= 0,
 * not bonded), which the caller is about to zero; it counts as dissipated.  Stiffnesses that
 * vanish with the contact radius (Mindlin, Marshall) hold no energy at delta = 0. */
static inline double demfem_contact_release(const demfem_contact_params *p,
                                            const demfem_contact *c, const double *hist,
                                            int ioff_t, int ioff_r, int ioff_tw)
{
  /* E_n + 1/2 F_n . dx: the stored energy plus the half of the last step's spring work that
   * velocity Verlet applies to the kinetic energy (F_n = -k h, dx = v dt with this call's
   * velocities); c holds n, vr, wi, wj, radi, radj, dt */
  const double *n = c->n, *wi = c->wi, *wj = c->wj, dt = c->dt;
  double e = 0.0, relrot[3];
  int k;
  relrot[0] = wi[0] - wj[0];
  relrot[1] = wi[1] - wj[1];
  relrot[2] = wi[2] - wj[2];
  if (ioff_t >= 0 && p->tangential == DEMFEM_TANGENTIAL_LINEAR_HISTORY) {
    const double *h = hist + ioff_t;
    double vnnr = c->vr[0] * n[0] + c->vr[1] * n[1] + c->vr[2] * n[2], wr[3], vtr[3];
    for (k = 0; k < 3; k++) wr[k] = c->radi * wi[k] + c->radj * wj[k];
    vtr[0] = c->vr[0] - n[0] * vnnr - (n[2] * wr[1] - n[1] * wr[2]);
    vtr[1] = c->vr[1] - n[1] * vnnr - (n[0] * wr[2] - n[2] * wr[0]);
    vtr[2] = c->vr[2] - n[2] * vnnr - (n[1] * wr[0] - n[0] * wr[1]);
    e += 0.5 * p->kt * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    e -= 0.5 * p->kt * (h[0] * vtr[0] + h[1] * vtr[1] + h[2] * vtr[2]) * dt;
  }
  if (ioff_r >= 0 && p->rolling == DEMFEM_ROLLING_SDS) {
    const double *h = hist + ioff_r;
    double Reff = c->radi * c->radj / (c->radi + c->radj), vrl[3];
    vrl[0] = Reff * (relrot[1] * n[2] - relrot[2] * n[1]);
    vrl[1] = Reff * (relrot[2] * n[0] - relrot[0] * n[2]);
    vrl[2] = Reff * (relrot[0] * n[1] - relrot[1] * n[0]);
    e += 0.5 * p->kr * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    e -= 0.5 * p->kr * (h[0] * vrl[0] + h[1] * vrl[1] + h[2] * vrl[2]) * dt;
  }
  if (ioff_tw >= 0 && p->twisting == DEMFEM_TWISTING_SDS) {
    double magtwist = relrot[0] * n[0] + relrot[1] * n[1] + relrot[2] * n[2];
    e += 0.5 * p->ktw * hist[ioff_tw] * hist[ioff_tw];
    e -= 0.5 * p->ktw * hist[ioff_tw] * magtwist * dt;
  }
  return e;
}

/* Boundary term of the damping work at the step a contact opens (see demfem_contact_eval):
 * 1/4 eta_n(delta = 0) v_n^2 dt for the normal dashpot (eta_n at zero overlap: zero for the
 * viscoelastic model and for tsuji/coeff_restitution with Hertz). */
static inline double demfem_contact_open_damping(const demfem_contact_params *p,
                                                 const demfem_contact *c)
{
  const double vnnr = c->vr[0] * c->n[0] + c->vr[1] * c->n[1] + c->vr[2] * c->n[2];
  double eta;
  if (p->damping == DEMFEM_DAMPING_VELOCITY) eta = p->damp_n;
  else if (p->damping == DEMFEM_DAMPING_MASS_VELOCITY) eta = p->damp_n * c->meff;
  else if (p->damping == DEMFEM_DAMPING_VISCOELASTIC || p->normal != DEMFEM_NORMAL_HOOKE)
    eta = 0.0;
  else eta = p->damp_n * sqrt(c->meff * p->kn);
  return 0.25 * eta * vnnr * vnnr * c->dt;
}

/* Dissipated work at the step a contact opens (delta <= 0, not bonded), with the exact
 * bookkeeping of demfem_contact_eval (c->ioff_d >= 0): the last step's forces act for the
 * half step, and the spring energy is lost.  c holds n, vr, wi, wj, radi, radj, r, dt.
 * The power below is the stored-force half of w in demfem_contact_eval_mode's exact block,
 * written twice on purpose: one inline helper for both cost 4.5 % more instructions in the
 * pair loop (callgrind, bench/pair/profile.py), for a cold path. */
static inline double demfem_contact_open(const demfem_contact *c, const double *hist)
{
  const double *wi = c->wi, *wj = c->wj, *hd = hist + c->ioff_d;
  double w = 0.0;
  int k;
  for (k = 0; k < 3; k++)
    w += hd[k] * c->vr[k] -
        hd[3 + k] * (c->radi * wi[k] + c->radj * wj[k] - 0.5 * hd[6] * (wi[k] + wj[k]));
  if (c->diss_rt)
    for (k = 0; k < 3; k++) w += hd[8 + k] * (wi[k] - wj[k]);
  return hd[7] - 0.5 * w * c->dt;
}

/* Energy stored in a bond (hist[ioff_b] == 1) at overlap delta. */
static inline double demfem_contact_bond_energy(const demfem_contact_params *p,
                                                const double *hist, int ioff_t, int ioff_r,
                                                int ioff_tw, int ioff_b, double delta)
{
  double dn = delta - hist[ioff_b + 1], e = 0.5 * p->bkn * dn * dn;
  const double *ht = hist + ioff_t, *hr = hist + ioff_r;
  e += 0.5 * p->bkt * (ht[0] * ht[0] + ht[1] * ht[1] + ht[2] * ht[2]);
  if (ioff_r >= 0) e += 0.5 * p->bkr * (hr[0] * hr[0] + hr[1] * hr[1] + hr[2] * hr[2]);
  if (ioff_tw >= 0) e += 0.5 * p->bktw * hist[ioff_tw] * hist[ioff_tw];
  return e;
}

/* The gran/hooke/history and gran/hertz/history laws of LAMMPS, with their arithmetic
 * (lever arm R instead of R - delta/2, history incremented before it is projected, and no
 * magnitude rescaling), for comparison with those styles ("gran/legacy yes" in the pair
 * style).  p->kn = kn, p->damp_n = gamma_n, p->kt = kt, p->damp_t * p->damp_n = gamma_t,
 * p->mu_t = xmu; hertz != 0 multiplies by sqrt(delta R_eff) as gran/hertz/history.
 * Tangential history only, no rolling/twisting/bonds. */
static inline void demfem_contact_eval_gran(const demfem_contact_params *p, demfem_contact *c,
                                            double *shear, int hertz)
{
  const double delx = c->del[0], dely = c->del[1], delz = c->del[2];
  const double r = c->r, rinv = 1.0 / r, rsq = r * r, rsqinv = 1.0 / rsq;
  const double radi = c->radi, radj = c->radj, radsum = radi + radj;
  const double *wi = c->wi, *wj = c->wj;
  const double dt = c->dt, meff = c->meff;
  const double kn = p->kn, kt = p->kt, gamman = p->damp_n, gammat = p->damp_t * p->damp_n;
  const double xmu = p->mu_t;
  const double vr1 = c->vr[0], vr2 = c->vr[1], vr3 = c->vr[2];
  double vnnr, vn1, vn2, vn3, vt1, vt2, vt3, wr1, wr2, wr3, vtr1, vtr2, vtr3;
  double damp, ccel, polyhertz = 1.0, shrmag, rsht, fs1, fs2, fs3, fs, fn, eafter, vtr[3];
  double hold[3];
  double delta = radsum - r, diss = 0.0, fne;

  vnnr = vr1 * delx + vr2 * dely + vr3 * delz;
  vn1 = delx * vnnr * rsqinv;
  vn2 = dely * vnnr * rsqinv;
  vn3 = delz * vnnr * rsqinv;
  vt1 = vr1 - vn1;
  vt2 = vr2 - vn2;
  vt3 = vr3 - vn3;
  wr1 = (radi * wi[0] + radj * wj[0]) * rinv;
  wr2 = (radi * wi[1] + radj * wj[1]) * rinv;
  wr3 = (radi * wi[2] + radj * wj[2]) * rinv;

  damp = meff * gamman * vnnr * rsqinv;
  ccel = kn * (radsum - r) * rinv - damp;
  if (hertz) {
    polyhertz = sqrt((radsum - r) * radi * radj / radsum);
    ccel *= polyhertz;
  }
  if (p->limit_damping && (ccel < 0.0)) ccel = 0.0;

  vtr1 = vt1 - (delz * wr2 - dely * wr3);
  vtr2 = vt2 - (delx * wr3 - delz * wr1);
  vtr3 = vt3 - (dely * wr1 - delx * wr2);

  hold[0] = shear[0];
  hold[1] = shear[1];
  hold[2] = shear[2];
  vtr[0] = vtr1;
  vtr[1] = vtr2;
  vtr[2] = vtr3;
  if (c->update) {
    shear[0] += vtr1 * dt;
    shear[1] += vtr2 * dt;
    shear[2] += vtr3 * dt;
  }
  shrmag = sqrt(shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2]);
  rsht = shear[0] * delx + shear[1] * dely + shear[2] * delz;
  rsht *= rsqinv;
  if (c->update) {
    shear[0] -= rsht * delx;
    shear[1] -= rsht * dely;
    shear[2] -= rsht * delz;
  }
  fs1 = -polyhertz * (kt * shear[0] + meff * gammat * vtr1);
  fs2 = -polyhertz * (kt * shear[1] + meff * gammat * vtr2);
  fs3 = -polyhertz * (kt * shear[2] + meff * gammat * vtr3);

  fs = sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
  fn = xmu * fabs(ccel * r);
  if (fs > fn) {
    if (shrmag != 0.0) {
      shear[0] = (fn / fs) * (shear[0] + meff * gammat * vtr1 / kt) - meff * gammat * vtr1 / kt;
      shear[1] = (fn / fs) * (shear[1] + meff * gammat * vtr2 / kt) - meff * gammat * vtr2 / kt;
      shear[2] = (fn / fs) * (shear[2] + meff * gammat * vtr3 / kt) - meff * gammat * vtr3 / kt;
      fs1 *= fn / fs;
      fs2 *= fn / fs;
      fs3 *= fn / fs;
    } else
      fs1 = fs2 = fs3 = 0.0;
  }
  eafter = 0.5 * polyhertz * kt *
      (shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2]);

  fne = kn * delta * polyhertz;
  c->energy = (hertz ? 0.4 : 0.5) * fne * delta + eafter;
  if (c->update && c->track) {
    double fel0 = -polyhertz * kt * shear[0], fel1 = -polyhertz * kt * shear[1],
           fel2 = -polyhertz * kt * shear[2];
    diss -= (ccel * r - fne) * (vnnr * rinv) * dt;
    diss -= ((fs1 - fel0) * vtr1 + (fs2 - fel1) * vtr2 + (fs3 - fel2) * vtr3) * dt;
    diss += demfem_contact_spring_diss(polyhertz * kt, hold, shear, vtr, dt, 3);
  }
  c->dissipated = diss;
  c->broke = 0;
  c->fn = ccel * r;
  c->fs[0] = fs1;
  c->fs[1] = fs2;
  c->fs[2] = fs3;
  c->f[0] = delx * ccel + fs1;
  c->f[1] = dely * ccel + fs2;
  c->f[2] = delz * ccel + fs3;
  c->tor[0] = rinv * (dely * fs3 - delz * fs2);
  c->tor[1] = rinv * (delz * fs1 - delx * fs3);
  c->tor[2] = rinv * (delx * fs2 - dely * fs1);
  c->dist_i = radi;
  c->dist_j = radj;
  c->ttw[0] = c->ttw[1] = c->ttw[2] = 0.0;
  c->troll[0] = c->troll[1] = c->troll[2] = 0.0;
}

#ifdef __cplusplus
}
#endif

#endif
