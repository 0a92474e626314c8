/* silo-lmp: pair style gran/wca -- Hirshfeld, Radzyner & Rapaport,
   Phys. Rev. E 56, 4404 (1997), Eqs. (3)-(6).
   Copyright (C) 2026 the silo-lmp developers.  GPL-2.0-or-later.

   Force on disk i from disk j, with r_ij = x_i - x_j, n = r_ij / r:
     Eq. (3)  f_r = 48 eps / r [ (sigma/r)^12 - 1/2 (sigma/r)^6 ] n      (r < r_c)
     Eq. (4)  f_n = -gamma_n (v_ij . n) n
     Eq. (5)  f_s = -min(mu |f_r + f_n|, gamma_s |v_t|) v_t / |v_t|
     Eq. (6)  v_t = tangential part of v_ij - (r/2) (omega_i + omega_j) x n
   The lever arm is half the centre distance (paper's Eq. 6), not the
   particle radius that LAMMPS's own granular styles use.  In 2D, v_t
   reduces to (v_ij . s) - (r/2)(w_i + w_j) with s = z x n; the paper's
   Eq. (6) prints "+" because of its sign convention for omega.  With the
   right-handed convention used by LAMMPS the sign here is the one whose
   power f_s . v_t is never positive (tested).
   The torque on each disk is -(r/2) n x f_s (equal for i and j).
   The damped normal force is NOT clipped: a separating pair can feel a net
   attraction from Eq. (4), exactly as the paper writes it.                  */

#include "pair_gran_wca.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {
// r_c / sigma = 2^(1/6): where the Lennard-Jones force vanishes (Eq. 3).
const double WCA_CUT_RATIO = 1.12246204830937298143;
// number of extra values single() returns in svector
const int NEXTRA = 6;
}    // namespace

PairGranWCA::PairGranWCA(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  restartinfo = 1;
  writedata = 1;
  need_spin = 0;
  single_extra = NEXTRA;
  svector = new double[NEXTRA];
  epsilon = sigma = gamma_n = gamma_s = mu = cut = nullptr;
}

PairGranWCA::~PairGranWCA()
{
  delete[] svector;
  svector = nullptr;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(cut);
    memory->destroy(epsilon);
    memory->destroy(sigma);
    memory->destroy(gamma_n);
    memory->destroy(gamma_s);
    memory->destroy(mu);
  }
}

void PairGranWCA::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(cut, n, n, "pair:cut");
  memory->create(epsilon, n, n, "pair:epsilon");
  memory->create(sigma, n, n, "pair:sigma");
  memory->create(gamma_n, n, n, "pair:gamma_n");
  memory->create(gamma_s, n, n, "pair:gamma_s");
  memory->create(mu, n, n, "pair:mu");
}

void PairGranWCA::contact(int itype, int jtype, double rsq, const double *del, const double *vrel,
                          const double *omegai, const double *omegaj, Contact &c) const
{
  const double r = std::sqrt(rsq);
  const double rinv = 1.0 / r;
  const double n[3] = {del[0] * rinv, del[1] * rinv, del[2] * rinv};

  // Eq. (3): WCA repulsion, and its energy shifted to zero at r_c
  const double eps = epsilon[itype][jtype];
  const double sr2 = sigma[itype][jtype] * sigma[itype][jtype] / rsq;
  const double sr6 = sr2 * sr2 * sr2;
  c.fwca = 24.0 * eps * sr6 * (2.0 * sr6 - 1.0) * rinv;
  const double src = 1.0 / WCA_CUT_RATIO;
  const double src6 = src * src * src * src * src * src;
  c.evdwl = 4.0 * eps * (sr6 * sr6 - sr6) - 4.0 * eps * (src6 * src6 - src6);

  // Eq. (4): normal viscous damping
  const double vn = vrel[0] * n[0] + vrel[1] * n[1] + vrel[2] * n[2];
  c.fdamp = -gamma_n[itype][jtype] * vn;
  const double fnormal = c.fwca + c.fdamp;

  c.ft[0] = c.ft[1] = c.ft[2] = 0.0;
  c.tor[0] = c.tor[1] = c.tor[2] = 0.0;
  c.vt = 0.0;

  // Eqs. (5)-(6): transverse damping capped by the Coulomb bound
  const double gs = gamma_s[itype][jtype];
  const double mus = mu[itype][jtype];
  if (gs > 0.0 && mus > 0.0) {
    double vs[3] = {vrel[0], vrel[1], vrel[2]};
    if (omegai) {
      const double half = 0.5 * r;
      const double w[3] = {omegai[0] + omegaj[0], omegai[1] + omegaj[1], omegai[2] + omegaj[2]};
      // surface velocity difference: v_ij - (r/2) (w x n)
      vs[0] -= half * (w[1] * n[2] - w[2] * n[1]);
      vs[1] -= half * (w[2] * n[0] - w[0] * n[2]);
      vs[2] -= half * (w[0] * n[1] - w[1] * n[0]);
    }
    const double vsn = vs[0] * n[0] + vs[1] * n[1] + vs[2] * n[2];
    const double vt[3] = {vs[0] - vsn * n[0], vs[1] - vsn * n[1], vs[2] - vsn * n[2]};
    c.vt = std::sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
    if (c.vt > 0.0) {
      const double fcap = mus * std::fabs(fnormal);
      const double fvisc = gs * c.vt;
      const double scale = -((fvisc < fcap) ? fvisc : fcap) / c.vt;
      c.ft[0] = scale * vt[0];
      c.ft[1] = scale * vt[1];
      c.ft[2] = scale * vt[2];
      // torque on i (and on j): -(r/2) n x f_s
      const double half = 0.5 * r;
      c.tor[0] = -half * (n[1] * c.ft[2] - n[2] * c.ft[1]);
      c.tor[1] = -half * (n[2] * c.ft[0] - n[0] * c.ft[2]);
      c.tor[2] = -half * (n[0] * c.ft[1] - n[1] * c.ft[0]);
    }
  }

  c.fi[0] = fnormal * n[0] + c.ft[0];
  c.fi[1] = fnormal * n[1] + c.ft[1];
  c.fi[2] = fnormal * n[2] + c.ft[2];
}

void PairGranWCA::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (evflag) {
    if (force->newton_pair) { if (need_spin) eval<1,1,1>(); else eval<1,1,0>(); }
    else { if (need_spin) eval<1,0,1>(); else eval<1,0,0>(); }
  } else {
    if (force->newton_pair) { if (need_spin) eval<0,1,1>(); else eval<0,1,0>(); }
    else { if (need_spin) eval<0,0,1>(); else eval<0,0,0>(); }
  }
  if (vflag_fdotr) virial_fdotr_compute();
}

template <int EVFLAG, int NEWTON_PAIR, int SPIN>
void PairGranWCA::eval()
{
  const double *const *const x = atom->x;
  const double *const *const v = atom->v;
  double *const *const f = atom->f;
  const double *const *const omega = SPIN ? atom->omega : nullptr;
  double *const *const torque = SPIN ? atom->torque : nullptr;
  const int *const type = atom->type;
  const int nlocal = atom->nlocal;
  const double *const special_lj = force->special_lj;
  const double src6 = 0.5;   // (sigma/r_c)^6 = 1/2
  const double eshift = 4.0 * (src6 * src6 - src6);

  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **const firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    const double vxi = v[i][0], vyi = v[i][1], vzi = v[i][2];
    double wxi = 0.0, wyi = 0.0, wzi = 0.0;
    if (SPIN) { wxi = omega[i][0]; wyi = omega[i][1]; wzi = omega[i][2]; }
    const double *const cutsqi = cutsq[itype];
    const double *const epsi = epsilon[itype];
    const double *const sigi = sigma[itype];
    const double *const gni = gamma_n[itype];
    const double *const gsi = gamma_s[itype];
    const double *const mui = mu[itype];
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0, txi = 0.0, tyi = 0.0, tzi = 0.0;

    for (int jj = 0; jj < jnum; jj++) {
      int j = jlist[jj];
      const double factor = special_lj[sbmask(j)];
      j &= NEIGHMASK;
      const double delx = xi - x[j][0], dely = yi - x[j][1], delz = zi - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const int jtype = type[j];
      if (rsq >= cutsqi[jtype] || factor == 0.0) continue;
      if (rsq == 0.0)
        error->one(FLERR, "Pair gran/wca: atoms {} and {} are at the same position", atom->tag[i],
                   atom->tag[j]);
      const double rinv = 1.0 / std::sqrt(rsq);
      const double r2inv = rinv * rinv;
      const double sig = sigi[jtype];
      const double sr2 = sig * sig * r2inv;
      const double sr6 = sr2 * sr2 * sr2;
      const double eps = epsi[jtype];
      const double fwca = 24.0 * eps * sr6 * (2.0 * sr6 - 1.0) * rinv;
      const double dvx = vxi - v[j][0], dvy = vyi - v[j][1], dvz = vzi - v[j][2];
      const double vn = (dvx * delx + dvy * dely + dvz * delz) * rinv;
      const double fnormal = fwca - gni[jtype] * vn;
      const double fn_r = factor * fnormal * rinv;
      double fx = fn_r * delx, fy = fn_r * dely, fz = fn_r * delz;
      double tx = 0.0, ty = 0.0, tz = 0.0;
      if (SPIN) {
        const double gs = gsi[jtype];
        const double fcap = mui[jtype] * std::fabs(fnormal);
        // surface velocity difference v_ij - (r/2) (w_i + w_j) x n = v_ij - 1/2 w x del
        const double wx = wxi + omega[j][0], wy = wyi + omega[j][1], wz = wzi + omega[j][2];
        const double vsx = dvx - 0.5 * (wy * delz - wz * dely);
        const double vsy = dvy - 0.5 * (wz * delx - wx * delz);
        const double vsz = dvz - 0.5 * (wx * dely - wy * delx);
        const double vsn_r = (vsx * delx + vsy * dely + vsz * delz) * r2inv;
        const double vtx = vsx - vsn_r * delx, vty = vsy - vsn_r * dely, vtz = vsz - vsn_r * delz;
        const double vt2 = vtx * vtx + vty * vty + vtz * vtz;
        // -min(gamma_s |v_t|, fcap) v_t/|v_t|: viscous branch needs no sqrt or division
        double scale = -gs;
        if (gs * gs * vt2 > fcap * fcap) scale = -fcap / std::sqrt(vt2);
        scale *= factor;
        const double ftx = scale * vtx, fty = scale * vty, ftz = scale * vtz;
        fx += ftx; fy += fty; fz += ftz;
        // torque on i and on j: -(r/2) n x f_s = -1/2 del x f_s
        tx = -0.5 * (dely * ftz - delz * fty);
        ty = -0.5 * (delz * ftx - delx * ftz);
        tz = -0.5 * (delx * fty - dely * ftx);
        txi += tx; tyi += ty; tzi += tz;
      }
      fxi += fx; fyi += fy; fzi += fz;
      if (NEWTON_PAIR || j < nlocal) {
        f[j][0] -= fx; f[j][1] -= fy; f[j][2] -= fz;
        if (SPIN) { torque[j][0] += tx; torque[j][1] += ty; torque[j][2] += tz; }
      }
      if (EVFLAG) {
        double evdwl = 0.0;
        if (eflag_either) evdwl = factor * (4.0 * eps * (sr6 * sr6 - sr6) - eps * eshift);
        ev_tally_xyz(i, j, nlocal, NEWTON_PAIR, evdwl, 0.0, fx, fy, fz, delx, dely, delz);
      }
    }
    f[i][0] += fxi; f[i][1] += fyi; f[i][2] += fzi;
    if (SPIN) { torque[i][0] += txi; torque[i][1] += tyi; torque[i][2] += tzi; }
  }
}

void PairGranWCA::settings(int narg, char **arg)
{
  if (narg != 0)
    error->all(FLERR, "Pair style gran/wca takes no arguments, got '{}'; "
               "parameters go in pair_coeff I J epsilon sigma gamma_n gamma_s mu", arg[0]);
}

void PairGranWCA::coeff(int narg, char **arg)
{
  if (narg != 7)
    error->all(FLERR, "Pair coeff for gran/wca expects 7 values: I J epsilon sigma gamma_n "
               "gamma_s mu (got {})", narg);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const char *names[5] = {"epsilon", "sigma", "gamma_n", "gamma_s", "mu"};
  double val[5];
  for (int k = 0; k < 5; k++) {
    val[k] = utils::numeric(FLERR, arg[2 + k], false, lmp);
    if (val[k] < 0.0)
      error->all(FLERR, "Pair coeff gran/wca: {} must be >= 0, got {}", names[k], val[k]);
  }
  if (val[1] <= 0.0) error->all(FLERR, "Pair coeff gran/wca: sigma must be > 0, got {}", val[1]);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      epsilon[i][j] = val[0];
      sigma[i][j] = val[1];
      gamma_n[i][j] = val[2];
      gamma_s[i][j] = val[3];
      mu[i][j] = val[4];
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0)
    error->all(FLERR, "Pair coeff gran/wca: types {} {} select no pair with I <= J", arg[0], arg[1]);
}

void PairGranWCA::init_style()
{
  need_spin = 0;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j] && gamma_s[i][j] > 0.0 && mu[i][j] > 0.0) need_spin = 1;

  if (need_spin && !(atom->omega_flag && atom->torque_flag))
    error->all(FLERR, "Pair gran/wca with gamma_s > 0 and mu > 0 needs per-atom omega and "
               "torque: use atom_style sphere (or set gamma_s = mu = 0)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair gran/wca damps relative velocities and needs ghost velocities: "
               "add 'comm_modify vel yes' before the first run");

  neighbor->add_request(this);
}

double PairGranWCA::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    // Mixing for unset I,J: epsilon and sigma follow pair_modify mix
    // (geometric by default); damping and friction use geometric means, so a
    // frictionless type (gamma_s or mu = 0) makes every pair with it frictionless.
    epsilon[i][j] = mix_energy(epsilon[i][i], epsilon[j][j], sigma[i][i], sigma[j][j]);
    sigma[i][j] = mix_distance(sigma[i][i], sigma[j][j]);
    gamma_n[i][j] = std::sqrt(gamma_n[i][i] * gamma_n[j][j]);
    gamma_s[i][j] = std::sqrt(gamma_s[i][i] * gamma_s[j][j]);
    mu[i][j] = std::sqrt(mu[i][i] * mu[j][j]);
  }
  cut[i][j] = WCA_CUT_RATIO * sigma[i][j];

  epsilon[j][i] = epsilon[i][j];
  sigma[j][i] = sigma[i][j];
  gamma_n[j][i] = gamma_n[i][j];
  gamma_s[j][i] = gamma_s[i][j];
  mu[j][i] = mu[i][j];
  cut[j][i] = cut[i][j];
  return cut[i][j];
}

double PairGranWCA::single(int i, int j, int itype, int jtype, double rsq, double /*factor_coul*/,
                           double factor_lj, double &fforce)
{
  double **x = atom->x;
  double **v = atom->v;
  const double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
  const double vrel[3] = {v[i][0] - v[j][0], v[i][1] - v[j][1], v[i][2] - v[j][2]};
  const bool spin = need_spin && atom->omega_flag;
  Contact c;
  contact(itype, jtype, rsq, del, vrel, spin ? atom->omega[i] : nullptr,
          spin ? atom->omega[j] : nullptr, c);
  // fforce * del is the normal part only; the transverse force is in svector
  fforce = factor_lj * (c.fwca + c.fdamp) / std::sqrt(rsq);
  svector[0] = factor_lj * c.fwca;
  svector[1] = factor_lj * c.fdamp;
  svector[2] = factor_lj * c.ft[0];
  svector[3] = factor_lj * c.ft[1];
  svector[4] = factor_lj * c.ft[2];
  svector[5] = c.vt;
  return factor_lj * c.evdwl;
}

void PairGranWCA::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        fwrite(&epsilon[i][j], sizeof(double), 1, fp);
        fwrite(&sigma[i][j], sizeof(double), 1, fp);
        fwrite(&gamma_n[i][j], sizeof(double), 1, fp);
        fwrite(&gamma_s[i][j], sizeof(double), 1, fp);
        fwrite(&mu[i][j], sizeof(double), 1, fp);
      }
    }
}

void PairGranWCA::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        double buf[5];
        if (me == 0) utils::sfread(FLERR, buf, sizeof(double), 5, fp, nullptr, error);
        MPI_Bcast(buf, 5, MPI_DOUBLE, 0, world);
        epsilon[i][j] = buf[0];
        sigma[i][j] = buf[1];
        gamma_n[i][j] = buf[2];
        gamma_s[i][j] = buf[3];
        mu[i][j] = buf[4];
      }
    }
}

void PairGranWCA::write_restart_settings(FILE *fp)
{
  fwrite(&mix_flag, sizeof(int), 1, fp);
}

void PairGranWCA::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) utils::sfread(FLERR, &mix_flag, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&mix_flag, 1, MPI_INT, 0, world);
}

void PairGranWCA::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    fprintf(fp, "%d %.15g %.15g %.15g %.15g %.15g\n", i, epsilon[i][i], sigma[i][i],
            gamma_n[i][i], gamma_s[i][i], mu[i][i]);
}

void PairGranWCA::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      fprintf(fp, "%d %d %.15g %.15g %.15g %.15g %.15g\n", i, j, epsilon[i][j], sigma[i][j],
              gamma_n[i][j], gamma_s[i][j], mu[i][j]);
}

void *PairGranWCA::extract(const char *str, int &dim)
{
  dim = 2;
  if (strcmp(str, "epsilon") == 0) return (void *) epsilon;
  if (strcmp(str, "sigma") == 0) return (void *) sigma;
  if (strcmp(str, "gamma_n") == 0) return (void *) gamma_n;
  if (strcmp(str, "gamma_s") == 0) return (void *) gamma_s;
  if (strcmp(str, "mu") == 0) return (void *) mu;
  return nullptr;
}
