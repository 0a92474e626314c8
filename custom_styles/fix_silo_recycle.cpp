/* silo-lmp: fix silo/recycle -- continuous feed of a 2D silo
   (Hirshfeld, Radzyner & Rapaport, Phys. Rev. E 56, 4404 (1997), Sec. III C).
   Copyright (C) 2026 the silo-lmp developers.  GPL-2.0-or-later.

   fix ID group silo/recycle base_y Y x_lo XL x_hi XH diameter D [keyword value ...]
   Syntax, rules and outputs: docs/recycler.md.

   Design (why the relocation is not done inside the run): fix rigid/small
   rebuilds body atoms from its body state every step, and mid-run atom
   exchange only reaches adjacent subdomains.  So this fix only *detects*
   (every step: centre of mass below base_y -> one exit record, gathered to
   every rank, written by rank 0) and *decides* (prepare_relocation(), called
   by the silo_recycle command between run chunks: due grains, strip
   profile, landing points, per-atom displacement).  The command moves atoms
   with displace_atoms (any distance, any rank), then finish_relocation()
   sets the new velocities; the next run's setup re-derives rigid bodies.  */

#include "fix_silo_recycle.h"

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
// defaults (docs/recycler.md)
const double DEFAULT_DROP = 2.0;             // grain diameters below the base (paper III C)
const double DEFAULT_GAP_FRACTION = 0.05;    // clearance above the landing height, in d
const int DEFAULT_VIN_WINDOW = 50;           // exits averaged for the measured inlet speed
const double DEFAULT_VIN = 1.0;              // inlet speed before any exit (sigma/tau)
const double DEFAULT_JITTER = 0.5;           // fraction of the strip width
const int DEFAULT_SEED = 5871;
const double DEFAULT_PARK_DEPTH = 10.0;      // parking zone starts drop + this many d below base
const double DEFAULT_HOLD = 1.0;    // recycle mode: due grains are held this many d below the drop depth
// obstacles considered for landing: atoms whose top lies at most this many
// grain diameters below the lowest strip height
const double OBSTACLE_BAND = 4.0;
// relative tolerance for "equally low" strips (ties broken at random)
const double TIE_TOL = 1.0e-9;
const int NVECTOR = 8;
const int RECORD = 6;    // kind, grain id, step, x, vx, vy
const int PLAN = 5;      // tag, dx, dy, vx, vy
const int DEFAULT_SYNC = 10;    // steps between merges of the buffered exit records
const double TWO_PI = 6.28318530717958647692;

struct Obstacle {
  double x, y, r;
};

// obstacles binned in x for fast landing searches
struct ObstacleGrid {
  double xmin, bw;
  std::vector<std::vector<Obstacle>> bins;
  ObstacleGrid(double lo, double hi, double width) : xmin(lo), bw(width)
  {
    int n = std::max(1, (int) std::ceil((hi - lo) / width));
    bins.resize(n);
  }
  int bin(double x) const
  {
    int b = (int) std::floor((x - xmin) / bw);
    return std::min(std::max(b, 0), (int) bins.size() - 1);
  }
  void add(const Obstacle &o) { bins[bin(o.x)].push_back(o); }
};

struct Member {
  tagint tag;
  double ux, uy, r, m;    // unwrapped position, radius, mass
  double ox, oy;          // offset from the grain's centre of mass
};

struct Grain {
  tagint gid;
  bigint step;
  double cx, cy;
  std::vector<Member> mem;
};
}    // namespace

/* ---------------------------------------------------------------------- */

FixSiloRecycle::FixSiloRecycle(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), crl(nullptr), fp(nullptr), disp(nullptr)
{
  const std::string me = "fix silo/recycle";
  if (domain->dimension != 2) error->all(FLERR, "{} requires a 2d simulation (dimension 2)", me);
  if (!atom->radius_flag)
    error->all(FLERR, "{} requires per-atom radius (atom_style sphere or hybrid with sphere)", me);

  mode = MODE_RECYCLE;
  place = PLACE_LOWEST;
  rigid = 0;
  base_y = x_lo = x_hi = diameter = std::numeric_limits<double>::quiet_NaN();
  drop = DEFAULT_DROP;
  strip_w = -1.0;
  vin_measured = 1;
  vin_window = DEFAULT_VIN_WINDOW;
  vin_value = DEFAULT_VIN;
  gap = -1.0;
  contact = 0.0;
  orient_random = 1;
  jitter = DEFAULT_JITTER;
  seed = DEFAULT_SEED;
  park_top = std::numeric_limits<double>::quiet_NaN();
  hold = DEFAULT_HOLD;
  rearm = -1.0;
  append = 0;
  sync_every = DEFAULT_SYNC;
  warned_bottom = 0;

  auto need = [&](int iarg, int n, const char *key) {
    if (iarg + n >= narg) error->all(FLERR, "{}: keyword '{}' needs {} value(s)", me, key, n);
  };
  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "base_y" || key == "x_lo" || key == "x_hi" || key == "diameter" || key == "drop" ||
        key == "strip" || key == "gap" || key == "contact" || key == "jitter" || key == "park" ||
        key == "rearm" || key == "sync" || key == "hold") {
      need(iarg, 1, arg[iarg]);
      double v = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (key == "base_y") base_y = v;
      else if (key == "x_lo") x_lo = v;
      else if (key == "x_hi") x_hi = v;
      else if (key == "diameter") diameter = v;
      else if (key == "drop") drop = v;
      else if (key == "strip") strip_w = v;
      else if (key == "gap") gap = v;
      else if (key == "contact") contact = v;
      else if (key == "jitter") jitter = v;
      else if (key == "park") park_top = v;
      else if (key == "hold") hold = v;
      else if (key == "sync") {
        sync_every = (int) v;
        if (sync_every < 1 || (double) sync_every != v)
          error->all(FLERR, "{}: sync expects a positive integer number of steps, got {}", me, arg[iarg + 1]);
      } else rearm = v;
      iarg += 2;
    } else if (key == "mode") {
      need(iarg, 1, "mode");
      const std::string v = arg[iarg + 1];
      if (v == "recycle") mode = MODE_RECYCLE;
      else if (v == "periodic") mode = MODE_PERIODIC;
      else if (v == "single") mode = MODE_SINGLE;
      else error->all(FLERR, "{}: mode expects recycle, periodic or single, got '{}'", me, v);
      iarg += 2;
    } else if (key == "place") {
      need(iarg, 1, "place");
      const std::string v = arg[iarg + 1];
      if (v == "lowest") place = PLACE_LOWEST;
      else if (v == "random") place = PLACE_RANDOM;
      else error->all(FLERR, "{}: place expects lowest or random, got '{}'", me, v);
      iarg += 2;
    } else if (key == "grain") {
      need(iarg, 1, "grain");
      const std::string v = arg[iarg + 1];
      if (v == "atom") {
        rigid = 0;
        iarg += 2;
      } else if (v == "rigid") {
        need(iarg, 2, "grain rigid");
        rigid = 1;
        rigid_id = arg[iarg + 2];
        iarg += 3;
      } else
        error->all(FLERR, "{}: grain expects 'atom' or 'rigid FIXID', got '{}'", me, v);
    } else if (key == "vin") {
      need(iarg, 1, "vin");
      const std::string v = arg[iarg + 1];
      if (v == "measured") {
        need(iarg, 3, "vin measured");
        vin_measured = 1;
        vin_window = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
        vin_value = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
        iarg += 4;
      } else if (v == "constant") {
        need(iarg, 2, "vin constant");
        vin_measured = 0;
        vin_value = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        iarg += 3;
      } else
        error->all(FLERR, "{}: vin expects 'measured NWIN V0' or 'constant V', got '{}'", me, v);
    } else if (key == "orient") {
      need(iarg, 1, "orient");
      const std::string v = arg[iarg + 1];
      if (v == "keep") orient_random = 0;
      else if (v == "random") orient_random = 1;
      else error->all(FLERR, "{}: orient expects keep or random, got '{}'", me, v);
      iarg += 2;
    } else if (key == "seed") {
      need(iarg, 1, "seed");
      seed = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (key == "log") {
      need(iarg, 1, "log");
      logname = arg[iarg + 1];
      if (logname == "none") logname.clear();
      iarg += 2;
    } else if (key == "append") {
      need(iarg, 1, "append");
      append = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else
      error->all(FLERR, "{}: unknown keyword '{}' (see docs/recycler.md)", me, key);
  }

  if (std::isnan(base_y) || std::isnan(x_lo) || std::isnan(x_hi) || std::isnan(diameter))
    error->all(FLERR, "{}: base_y, x_lo, x_hi and diameter are required", me);
  if (x_hi <= x_lo) error->all(FLERR, "{}: x_hi ({}) must exceed x_lo ({})", me, x_hi, x_lo);
  if (diameter <= 0.0) error->all(FLERR, "{}: diameter must be > 0, got {}", me, diameter);
  if (drop < 0.0) error->all(FLERR, "{}: drop must be >= 0 grain diameters, got {}", me, drop);
  if (strip_w < 0.0) strip_w = diameter;
  if (strip_w == 0.0) error->all(FLERR, "{}: strip width must be > 0", me);
  nstrip = std::max(1, (int) std::lround((x_hi - x_lo) / strip_w));
  strip_w = (x_hi - x_lo) / nstrip;
  if (gap < 0.0) gap = DEFAULT_GAP_FRACTION * diameter;
  if (contact < 0.0) error->all(FLERR, "{}: contact must be >= 0 (0 = r_i + r_j), got {}", me, contact);
  if (jitter < 0.0 || jitter > 1.0) error->all(FLERR, "{}: jitter must be in [0,1], got {}", me, jitter);
  if (vin_window < 1) error->all(FLERR, "{}: vin measured window must be >= 1, got {}", me, vin_window);
  if (vin_value < 0.0) error->all(FLERR, "{}: inlet speed must be >= 0, got {}", me, vin_value);
  if (seed <= 0) error->all(FLERR, "{}: seed must be a positive integer, got {}", me, seed);
  if (std::isnan(park_top)) park_top = base_y - (drop + DEFAULT_PARK_DEPTH) * diameter;
  if (park_top >= base_y - drop * diameter)
    error->all(FLERR, "{}: park ({}) must lie below base_y - drop*diameter ({})", me, park_top,
               base_y - drop * diameter);
  if (hold < 0.0) error->all(FLERR, "{}: hold must be >= 0 grain diameters, got {}", me, hold);
  // below freeze_y every grain atom is braked to rest: parking zone (single) or
  // holding zone of due grains waiting for silo_recycle (recycle)
  freeze_y = (mode == MODE_SINGLE) ? park_top
           : (mode == MODE_RECYCLE) ? base_y - (drop + hold) * diameter
                                    : -std::numeric_limits<double>::max();
  if (rearm < 0.0) rearm = std::max(drop, 1.0) * diameter;
  if (mode == MODE_PERIODIC && !domain->yperiodic)
    error->all(FLERR, "{}: mode periodic needs a periodic y boundary", me);

  if (rigid) {
    if (!atom->molecule_flag)
      error->all(FLERR, "{}: grain rigid needs molecule ids (e.g. atom_style hybrid sphere molecular)", me);
    Fix *fr = modify->get_fix_by_id(rigid_id);
    if (!fr)
      error->all(FLERR, "{}: grain rigid {}: no such fix (define fix rigid/small before this fix)", me,
                 rigid_id);
    if (!utils::strmatch(fr->style, "^rigid/small"))
      error->all(FLERR, "{}: grain rigid {}: fix style is {}, expected rigid/small", me, rigid_id,
                 fr->style);
    crl_id = std::string(id) + "_silo_rigid_local";
    crl = modify->add_compute(fmt::format("{} all rigid/local {} mol x y vx vy", crl_id, rigid_id));
  }

  scalar_flag = 1;
  extscalar = 0;
  vector_flag = 1;
  size_vector = NVECTOR;
  extvector = 0;
  global_freq = 1;
  peratom_flag = 1;
  size_peratom_cols = 2;
  peratom_freq = 1;
  nevery = 1;

  nexit = nrecycled = nparked = ncalls = 0;
  last_vin = vin_value;
  last_hmin = last_hmax = base_y;
  moved_to_park = 0;
  park_pitch = -1.0;
  rng.seed((unsigned long long) seed);

  FixSiloRecycle::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  for (int i = 0; i < atom->nlocal; i++) disp[i][0] = disp[i][1] = 0.0;

  if (comm->me == 0 && !logname.empty()) {
    fp = fopen(logname.c_str(), append ? "a" : "w");
    if (!fp) error->one(FLERR, "{}: cannot open exit log '{}': {}", me, logname, utils::getsyserror());
    if (!append || ftell(fp) == 0) {
      fputs("# silo-lmp exit log v1\n# columns: step id x vx vy\n", fp);
      fflush(fp);
    }
  }
}

/* ---------------------------------------------------------------------- */

FixSiloRecycle::~FixSiloRecycle()
{
  if (fp) fclose(fp);
  if (modify && !crl_id.empty() && modify->get_compute_by_id(crl_id)) modify->delete_compute(crl_id);
  if (atom) atom->delete_callback(id, Atom::GROW);
  memory->destroy(disp);
}

int FixSiloRecycle::setmask()
{
  int mask = END_OF_STEP;
  if (mode != MODE_PERIODIC) mask |= POST_FORCE;
  return mask;
}

const char *FixSiloRecycle::group_name() const { return group->names[igroup]; }

/* ---------------------------------------------------------------------- */

void FixSiloRecycle::init()
{
  if (rigid) {
    crl = modify->get_compute_by_id(crl_id);
    if (!crl) error->all(FLERR, "fix silo/recycle: internal compute {} vanished", crl_id);
    if (!modify->get_fix_by_id(rigid_id))
      error->all(FLERR, "fix silo/recycle: grain rigid {}: fix was deleted", rigid_id);
  }
  if (mode != MODE_PERIODIC) check_post_force_order();
}

// single mode replaces the force of parked atoms: every other force fix must act before us
void FixSiloRecycle::check_post_force_order()
{
  int mine = -1;
  for (int i = 0; i < modify->nfix; i++)
    if (modify->fix[i] == this) mine = i;
  for (int i = mine + 1; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    // rigid fixes only sum forces later; enforce2d only zeroes z components
    if ((modify->fmask[i] & POST_FORCE) && !utils::strmatch(f->style, "^rigid") &&
        !utils::strmatch(f->style, "^enforce2d"))
      error->all(FLERR,
                 "fix silo/recycle {} (modes recycle and single brake grains below the hold/park "
                 "level) must be defined after fix {} ({}), which adds forces in post_force",
                 id, f->id, f->style);
  }
}

void FixSiloRecycle::setup(int vflag)
{
  if (mode != MODE_PERIODIC) post_force(vflag);
}

/* ----------------------------------------------------------------------
   single mode: freeze everything below the top of the parking zone;
   recycle mode: freeze due grains 'hold' diameters below the drop depth
   until silo_recycle moves them (no atoms fall out of the box between calls).
   The braking force -m v / dt stops a disk (velocity Verlet) or a rigid
   body (rigid/small sums atom forces) within two steps, gravity excluded.
------------------------------------------------------------------------- */

void FixSiloRecycle::post_force(int)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **torque = atom->torque;
  double **omega = atom->omega;
  double *rmass = atom->rmass;
  double *mass = atom->mass;
  int *type = atom->type;
  int *mask = atom->mask;
  const double inv_dt = 1.0 / update->dt;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit) || x[i][1] >= freeze_y) continue;
    const double m = rmass ? rmass[i] : mass[type[i]];
    for (int k = 0; k < 3; k++) f[i][k] = -m * v[i][k] * inv_dt;
    if (torque) torque[i][0] = torque[i][1] = torque[i][2] = 0.0;
    if (omega && !rigid) omega[i][0] = omega[i][1] = omega[i][2] = 0.0;
  }
}

/* ----------------------------------------------------------------------
   every step: find base crossings (and re-arms in periodic mode) of local
   grains and buffer them with their step.  Buffers are merged on every rank
   every 'sync' steps, before any output of the count, at the end of a run
   and before a relocation: a grain that migrated to another rank inside a
   sync window may be reported twice, the merge keeps its earliest record.
------------------------------------------------------------------------- */

void FixSiloRecycle::end_of_step()
{
  const double yrearm = base_y + rearm;
  const bigint step = update->ntimestep;
  auto check = [&](tagint gid, double x, double y, double vx, double vy) {
    if (exited.find(gid) == exited.end()) {
      // In periodic mode a grain that wraps upward through the top of the box arrives
      // below the base moving up: that is not a fall through the hole (Sec. III C), so
      // there an exit also needs vy < 0; it counts once the grain falls below the base.
      if (y < base_y && (mode != MODE_PERIODIC || vy < 0.0) &&
          (mode != MODE_SINGLE || y >= park_top) && !buffered_exit.count(gid)) {
        buf.insert(buf.end(), {(double) EV_EXIT, (double) gid, (double) step, x, vx, vy});
        buffered_exit.insert(gid);
      }
    } else if (mode == MODE_PERIODIC && y >= yrearm && !buffered_rearm.count(gid)) {
      buf.insert(buf.end(), {(double) EV_REARM, (double) gid, (double) step, x, vx, vy});
      buffered_rearm.insert(gid);
    }
  };

  if (rigid) {
    crl->compute_local();
    double **a = crl->array_local;
    for (int n = 0; n < crl->size_local_rows; n++)
      check((tagint) a[n][0], a[n][1], a[n][2], a[n][3], a[n][4]);
  } else {
    double **x = atom->x;
    double **v = atom->v;
    tagint *tag = atom->tag;
    int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      // cheap pre-filter: only grains below the base or (periodic) exited ones matter
      if (x[i][1] >= base_y && (mode != MODE_PERIODIC || exited.empty())) continue;
      check(tag[i], x[i][0], x[i][1], v[i][0], v[i][1]);
    }
  }
  if (step % sync_every == 0) sync_events();
}

void FixSiloRecycle::sync_events()
{
  const int nprocs = comm->nprocs;
  int n = (int) buf.size();
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = total;
    total += counts[p];
  }
  if (total == 0) return;
  std::vector<double> all(total);
  MPI_Allgatherv(buf.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                 world);
  buf.clear();
  buffered_exit.clear();
  buffered_rearm.clear();
  // chronological, then by grain id: independent of the decomposition
  std::vector<int> order(total / RECORD);
  for (size_t k = 0; k < order.size(); k++) order[k] = (int) k;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const double *ra = &all[a * RECORD], *rb = &all[b * RECORD];
    if (ra[2] != rb[2]) return ra[2] < rb[2];
    if (ra[1] != rb[1]) return ra[1] < rb[1];
    return ra[0] < rb[0];
  });
  for (int k : order) {
    const double *r = &all[k * RECORD];
    const tagint gid = (tagint) r[1];
    const bigint step = (bigint) r[2];
    if ((int) r[0] == EV_EXIT) {
      if (exited.count(gid)) continue;    // same pass reported again from another rank
      exited[gid] = step;
      nexit++;
      recent_vy.push_back(std::fabs(r[5]));
      while ((int) recent_vy.size() > vin_window) recent_vy.pop_front();
      if (fp)
        fprintf(fp, BIGINT_FORMAT " " TAGINT_FORMAT " %.10g %.10g %.10g\n", step, gid, r[3], r[4],
                r[5]);
    } else {
      exited.erase(gid);
    }
  }
}

void FixSiloRecycle::post_run()
{
  sync_events();
  if (fp) fflush(fp);
}

double FixSiloRecycle::inlet_speed() const
{
  if (!vin_measured || recent_vy.empty()) return vin_value;
  double s = 0.0;
  for (double v : recent_vy) s += v;
  return s / recent_vy.size();
}

tagint FixSiloRecycle::grain_id(int i) const
{
  return rigid ? atom->molecule[i] : atom->tag[i];
}

/* ----------------------------------------------------------------------
   between runs: choose due grains and their new positions.  Every rank
   sends the atoms of exited grains and the surface obstacles to rank 0,
   rank 0 places the grains and broadcasts per-atom (tag, dx, dy, vx, vy).
------------------------------------------------------------------------- */

bigint FixSiloRecycle::prepare_relocation()
{
  newvel.clear();
  moved_grains.clear();
  moved_to_park = 0;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) disp[i][0] = disp[i][1] = 0.0;
  sync_events();
  if (mode == MODE_PERIODIC || exited.empty()) return 0;

  double **x = atom->x;
  imageint *image = atom->image;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  double *mass = atom->mass;
  int *type = atom->type;
  int *mask = atom->mask;
  tagint *tag = atom->tag;
  const int me = comm->me, nprocs = comm->nprocs;

  auto gatherv0 = [&](const std::vector<double> &loc) {
    int n = (int) loc.size();
    std::vector<int> counts(nprocs), displs(nprocs);
    MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world);
    std::vector<double> all;
    if (me == 0) {
      int tot = 0;
      for (int p = 0; p < nprocs; p++) {
        displs[p] = tot;
        tot += counts[p];
      }
      all.resize(tot);
    }
    // const_cast: LAMMPS's serial STUBS/mpi.h declares the send buffer non-const
    MPI_Gatherv(const_cast<double *>(loc.data()), n, MPI_DOUBLE, all.data(), counts.data(),
                displs.data(), MPI_DOUBLE, 0, world);
    return all;
  };

  // 1. atoms of exited grains: gid, tag, unwrapped x, y, radius, mass
  std::vector<double> loc;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const tagint gid = grain_id(i);
    if (!exited.count(gid)) continue;
    double u[3];
    domain->unmap(x[i], image[i], u);
    const double m = rmass ? rmass[i] : mass[type[i]];
    loc.insert(loc.end(), {(double) gid, (double) tag[i], u[0], u[1], radius[i], m});
  }
  std::vector<double> gath = gatherv0(loc);

  // 2. strip heights: highest top (y + r) of non-exited grains in each strip
  std::vector<double> hloc(nstrip, -std::numeric_limits<double>::max()), h(nstrip);
  double rmax_loc = 0.0;
  for (int i = 0; i < nlocal; i++) {
    rmax_loc = std::max(rmax_loc, radius[i]);
    if (!(mask[i] & groupbit) || x[i][1] < base_y) continue;
    if (exited.count(grain_id(i))) continue;
    const double xi = x[i][0];
    if (xi < x_lo || xi >= x_hi) continue;
    const int s = std::min(nstrip - 1, (int) ((xi - x_lo) / strip_w));
    hloc[s] = std::max(hloc[s], x[i][1] + radius[i]);
  }
  MPI_Allreduce(hloc.data(), h.data(), nstrip, MPI_DOUBLE, MPI_MAX, world);
  double rmax;
  MPI_Allreduce(&rmax_loc, &rmax, 1, MPI_DOUBLE, MPI_MAX, world);
  double hmin = std::numeric_limits<double>::max(), hmax = -hmin;
  for (int s = 0; s < nstrip; s++) {
    if (h[s] < base_y) h[s] = base_y;    // empty strip: the base
    hmin = std::min(hmin, h[s]);
    hmax = std::max(hmax, h[s]);
  }

  // 3. obstacles near and above the surface: every atom (walls included) except exited grains
  const double band_lo = hmin - OBSTACLE_BAND * diameter;
  const double xmargin = 2.0 * diameter + 2.0 * rmax + contact + gap;
  loc.clear();
  if (mode == MODE_RECYCLE) {
    for (int i = 0; i < nlocal; i++) {
      if (x[i][1] + radius[i] < band_lo) continue;
      if ((mask[i] & groupbit) && exited.count(grain_id(i))) continue;
      if (!domain->xperiodic && (x[i][0] < x_lo - xmargin || x[i][0] > x_hi + xmargin)) continue;
      loc.insert(loc.end(), {x[i][0], x[i][1], radius[i]});
    }
  }
  std::vector<double> obs = gatherv0(loc);

  // 4. rank 0: assemble due grains, place them, build the per-atom list
  std::vector<double> out;    // per atom: tag, dx, dy, vx, vy
  std::vector<double> grains_out;    // gid of each moved grain
  double vin = inlet_speed();
  if (me == 0) {
    std::map<tagint, Grain> gm;
    for (size_t k = 0; k + 6 <= gath.size(); k += 6) {
      Grain &g = gm[(tagint) gath[k]];
      g.gid = (tagint) gath[k];
      g.mem.push_back({(tagint) gath[k + 1], gath[k + 2], gath[k + 3], gath[k + 4], gath[k + 5], 0, 0});
    }
    std::vector<Grain> due;
    const double ydue = base_y - drop * diameter;
    for (auto &kv : gm) {
      Grain &g = kv.second;
      double mt = 0, sx = 0, sy = 0;
      for (auto &m : g.mem) {
        mt += m.m;
        sx += m.m * m.ux;
        sy += m.m * m.uy;
      }
      g.cx = sx / mt;
      g.cy = sy / mt;
      if (g.cy >= ydue) continue;
      // in single mode a grain already frozen in a slot stays there; it is not in 'exited'
      g.step = exited[g.gid];
      for (auto &m : g.mem) {
        m.ox = m.ux - g.cx;
        m.oy = m.uy - g.cy;
      }
      due.push_back(g);
    }
    // a fixed box bottom loses atoms that fall out of it before the next silo_recycle
    if (domain->boundary[1][0] == 1 && !warned_bottom) {
      double ylow = std::numeric_limits<double>::max();
      for (auto &g : due) ylow = std::min(ylow, g.cy);
      if (ylow < domain->boxlo[1] + diameter) {
        error->warning(FLERR,
                       "fix silo/recycle {}: a due grain fell to y = {}, within one grain diameter "
                       "of the fixed box bottom {}: call silo_recycle more often, extend the box "
                       "or use boundary m in y, or atoms will be lost",
                       id, ylow, domain->boxlo[1]);
        warned_bottom = 1;
      }
    }
    std::sort(due.begin(), due.end(), [](const Grain &a, const Grain &b) {
      return a.step != b.step ? a.step < b.step : a.gid < b.gid;
    });

    const double cmax = contact > 0.0 ? contact : 2.0 * rmax;
    const double xlo_grid = (domain->xperiodic ? domain->boxlo[0] : x_lo) - xmargin;
    const double xhi_grid = (domain->xperiodic ? domain->boxhi[0] : x_hi) + xmargin;
    ObstacleGrid grid(xlo_grid, xhi_grid, cmax);
    auto add_obstacle = [&](double ox, double oy, double orad) {
      grid.add({ox, oy, orad});
      if (domain->xperiodic) {    // periodic images near the x boundaries
        if (ox < domain->boxlo[0] + xmargin) grid.add({ox + domain->xprd, oy, orad});
        if (ox > domain->boxhi[0] - xmargin) grid.add({ox - domain->xprd, oy, orad});
      }
    };
    for (size_t k = 0; k + 2 < obs.size(); k += 3) add_obstacle(obs[k], obs[k + 1], obs[k + 2]);

    std::uniform_real_distribution<double> uni(0.0, 1.0);
    auto landing = [&](const Grain &g, double xc) {
      double y = -std::numeric_limits<double>::max();
      for (auto &m : g.mem) y = std::max(y, base_y + m.r - m.oy);    // floor: the base line
      for (auto &m : g.mem) {
        const double xm = xc + m.ox;
        const int b0 = grid.bin(xm - cmax), b1 = grid.bin(xm + cmax);
        for (int b = b0; b <= b1; b++)
          for (auto &o : grid.bins[b]) {
            const double c = contact > 0.0 ? contact : m.r + o.r;
            const double dx = xm - o.x;
            if (std::fabs(dx) >= c) continue;
            y = std::max(y, o.y + std::sqrt(c * c - dx * dx) - m.oy);
          }
      }
      return y;
    };

    for (auto &g : due) {
      if (rigid && orient_random && mode == MODE_RECYCLE) {
        const double th = TWO_PI * uni(rng), cs = std::cos(th), sn = std::sin(th);
        for (auto &m : g.mem) {
          const double ox = cs * m.ox - sn * m.oy, oy = sn * m.ox + cs * m.oy;
          m.ox = ox;
          m.oy = oy;
        }
      }
      double ext = 0.0, rgr = 0.0;    // bounding radius of the grain about its centre
      for (auto &m : g.mem) {
        ext = std::max(ext, std::sqrt(m.ox * m.ox + m.oy * m.oy) + m.r);
        rgr = std::max(rgr, m.r);
      }
      double tx, ty, tvy;
      if (mode == MODE_SINGLE) {
        if (park_pitch < 0.0) park_pitch = std::max(diameter, 2.0 * ext) + cmax + gap;
        const int ncol = std::max(1, (int) ((x_hi - x_lo) / park_pitch));
        const bigint slot = nparked + moved_to_park;
        tx = x_lo + ((double) (slot % ncol) + 0.5) * park_pitch;
        ty = park_top - ((double) (slot / ncol) + 0.5) * park_pitch;
        if (domain->boundary[1][0] == 1 && ty - park_pitch < domain->boxlo[1])
          error->one(FLERR,
                     "fix silo/recycle {}: parking slot {} at y = {} is below the box bottom {}; "
                     "extend the box or use boundary m in y",
                     id, slot, ty, domain->boxlo[1]);
        tvy = 0.0;
        moved_to_park++;
      } else {
        const bool clamp = !domain->xperiodic;
        const double xa = x_lo + ext, xb = x_hi - ext;
        auto clampx = [&](double xx) {
          if (!clamp) return xx;
          if (xb <= xa) return 0.5 * (x_lo + x_hi);
          return std::min(std::max(xx, xa), xb);
        };
        if (place == PLACE_RANDOM) {
          tx = clampx(x_lo + uni(rng) * (x_hi - x_lo));
        } else {
          std::vector<double> land(nstrip);
          double best = std::numeric_limits<double>::max();
          for (int s = 0; s < nstrip; s++) {
            land[s] = landing(g, clampx(x_lo + (s + 0.5) * strip_w));
            best = std::min(best, land[s]);
          }
          std::vector<int> ties;
          const double tol = TIE_TOL * std::max(1.0, std::fabs(best));
          for (int s = 0; s < nstrip; s++)
            if (land[s] <= best + tol) ties.push_back(s);
          const int s = ties[std::min((int) ties.size() - 1, (int) (uni(rng) * ties.size()))];
          tx = clampx(x_lo + (s + 0.5 + jitter * (uni(rng) - 0.5)) * strip_w);
        }
        ty = landing(g, tx) + gap;
        if (domain->boundary[1][1] == 1 && ty + ext > domain->boxhi[1])
          error->one(FLERR,
                     "fix silo/recycle {}: recycled grain {} would sit at y = {} above the box top "
                     "{}; make the box taller or use boundary m in y",
                     id, g.gid, ty, domain->boxhi[1]);
        tvy = -vin;
      }
      for (auto &m : g.mem) {
        const double nx = tx + m.ox, ny = ty + m.oy;
        out.insert(out.end(), {(double) m.tag, nx - m.ux, ny - m.uy, 0.0, tvy});
        if (mode == MODE_RECYCLE) add_obstacle(nx, ny, m.r);
      }
      grains_out.push_back((double) g.gid);
    }
  }

  // 5. broadcast the plan
  int sizes[3] = {(int) out.size(), (int) grains_out.size(), moved_to_park};
  MPI_Bcast(sizes, 3, MPI_INT, 0, world);
  out.resize(sizes[0]);
  grains_out.resize(sizes[1]);
  moved_to_park = sizes[2];
  MPI_Bcast(out.data(), sizes[0], MPI_DOUBLE, 0, world);
  MPI_Bcast(grains_out.data(), sizes[1], MPI_DOUBLE, 0, world);
  MPI_Bcast(&park_pitch, 1, MPI_DOUBLE, 0, world);

  std::unordered_map<tagint, int> row;
  for (int k = 0; k < sizes[0] / PLAN; k++) {
    const double *r = &out[k * PLAN];
    newvel[(tagint) r[0]] = {r[3], r[4]};
    row[(tagint) r[0]] = k;
  }
  for (double gid : grains_out) moved_grains.push_back((tagint) gid);
  for (int i = 0; i < nlocal; i++) {
    auto it = row.find(tag[i]);
    if (it == row.end()) continue;
    disp[i][0] = out[it->second * PLAN + 1];
    disp[i][1] = out[it->second * PLAN + 2];
  }
  if (mode == MODE_RECYCLE && !moved_grains.empty()) {
    last_vin = vin;
    last_hmin = hmin;
    last_hmax = hmax;
  }
  return (bigint) (sizes[0] / PLAN);
}

/* ---------------------------------------------------------------------- */

void FixSiloRecycle::finish_relocation()
{
  double **v = atom->v;
  double **omega = atom->omega;
  double **angmom = atom->angmom;
  tagint *tag = atom->tag;
  for (int i = 0; i < atom->nlocal; i++) {
    disp[i][0] = disp[i][1] = 0.0;
    auto it = newvel.find(tag[i]);
    if (it == newvel.end()) continue;
    v[i][0] = it->second.first;
    v[i][1] = it->second.second;
    v[i][2] = 0.0;
    if (omega) omega[i][0] = omega[i][1] = omega[i][2] = 0.0;
    if (angmom) angmom[i][0] = angmom[i][1] = angmom[i][2] = 0.0;
  }
  for (tagint gid : moved_grains) exited.erase(gid);
  const bigint nmoved = (bigint) moved_grains.size();
  if (mode == MODE_SINGLE) nparked += moved_to_park;
  else nrecycled += nmoved;
  if (nmoved) ncalls++;
  newvel.clear();
  moved_grains.clear();
  moved_to_park = 0;
}

/* ---------------------------------------------------------------------- */

// thermo and variables call these on every rank at the same step: safe to merge here
double FixSiloRecycle::compute_scalar()
{
  sync_events();
  return (double) nexit;
}

double FixSiloRecycle::compute_vector(int n)
{
  sync_events();
  switch (n) {
    case 0: return (double) nexit;
    case 1: return (double) nrecycled;
    case 2: return (double) nparked;
    case 3: return (double) exited.size();
    case 4: return last_vin;
    case 5: return last_hmin;
    case 6: return last_hmax;
    case 7: return (double) ncalls;
  }
  return 0.0;
}

/* ---- per-atom displacement array: follows atoms through sort/exchange ---- */

void FixSiloRecycle::grow_arrays(int nmax)
{
  memory->grow(disp, nmax, 2, "silo/recycle:disp");
  array_atom = disp;
}

void FixSiloRecycle::copy_arrays(int i, int j, int)
{
  disp[j][0] = disp[i][0];
  disp[j][1] = disp[i][1];
}

int FixSiloRecycle::pack_exchange(int i, double *buf)
{
  buf[0] = disp[i][0];
  buf[1] = disp[i][1];
  return 2;
}

int FixSiloRecycle::unpack_exchange(int nlocal, double *buf)
{
  disp[nlocal][0] = buf[0];
  disp[nlocal][1] = buf[1];
  return 2;
}

double FixSiloRecycle::memory_usage() { return 2.0 * atom->nmax * sizeof(double); }
